model:
  name: escape-3
  fingerprint: 50659925b419af53
class:
  kind: fsc
  memory: 1
  controller: obs
  deterministic: true
initial_memory: m0
actions:
  m0:
    init:
    - south
    walls-NW_agent-E:
    - south
    walls-NW_agent-none:
    - north
    walls-NW_agent-S:
    - east
    walls-N_agent-W:
    - south
    walls-N_agent-E:
    - west
    walls-N_agent-none:
    - north
    walls-N_agent-S:
    - east
    walls-NE_agent-none:
    - north
    walls-NE_agent-W:
    - south
    walls-NE_agent-S:
    - west
    walls-W_agent-N:
    - south
    walls-W_agent-none:
    - west
    walls-W_agent-E:
    - north
    walls-W_agent-S:
    - north
    walls-none_agent-none:
    - east
    walls-none_agent-N:
    - south
    walls-none_agent-W:
    - north
    walls-none_agent-E:
    - north
    walls-none_agent-S:
    - north
    walls-E_agent-none:
    - east
    walls-E_agent-N:
    - south
    walls-E_agent-W:
    - north
    walls-E_agent-S:
    - north
    walls-SW_agent-none:
    - south
    walls-SW_agent-N:
    - east
    walls-SW_agent-E:
    - north
    walls-S_agent-none:
    - south
    walls-S_agent-N:
    - east
    walls-S_agent-W:
    - north
    walls-S_agent-E:
    - west
    walls-SE_agent-none:
    - south
    walls-SE_agent-N:
    - west
    walls-SE_agent-W:
    - north
