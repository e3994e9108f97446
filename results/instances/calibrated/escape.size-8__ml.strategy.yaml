model:
  name: escape-8
  fingerprint: 4f1e1297dd0f69fd
class:
  kind: memoryless
  memory: 1
  controller: obs
  deterministic: false
initial_memory: m0
actions:
  m0:
    init:
    - north
    walls-NW_agent-E:
    - south
    walls-NW_agent-none:
    - north
    - west
    walls-NW_agent-S:
    - east
    walls-N_agent-W:
    - east
    walls-N_agent-E:
    - west
    walls-N_agent-none:
    - north
    walls-N_agent-S:
    - east
    - west
    walls-NE_agent-none:
    - east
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
    - south
    walls-W_agent-S:
    - north
    walls-none_agent-none:
    - east
    - north
    walls-none_agent-N:
    - east
    - north
    - south
    - west
    walls-none_agent-W:
    - south
    walls-none_agent-E:
    - east
    - north
    - south
    - west
    walls-none_agent-S:
    - east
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
    - west
    walls-SW_agent-N:
    - east
    walls-SW_agent-E:
    - north
    walls-S_agent-none:
    - south
    walls-S_agent-N:
    - west
    walls-S_agent-W:
    - north
    walls-S_agent-E:
    - west
    walls-SE_agent-none:
    - west
    walls-SE_agent-N:
    - west
    walls-SE_agent-W:
    - north
