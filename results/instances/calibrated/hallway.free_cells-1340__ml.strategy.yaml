model:
  name: hallway-52x37-s1
  fingerprint: 49838383a94f08f2
class:
  kind: memoryless
  memory: 1
  controller: obs
  deterministic: false
initial_memory: m0
actions:
  m0:
    walls-FL..:
    - forward
    - turn-right
    walls-.L.B:
    - turn-left
    walls-..RB:
    - forward
    walls-F.R.:
    - forward
    - turn-right
    walls-F..B:
    - forward
    - turn-left
    walls-.LR.:
    - forward
    walls-F...:
    - forward
    - turn-right
    walls-.L..:
    - forward
    - turn-right
    walls-...B:
    - turn-left
    walls-..R.:
    - forward
    walls-....:
    - turn-right
