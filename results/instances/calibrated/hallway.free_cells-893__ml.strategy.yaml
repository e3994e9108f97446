model:
  name: hallway-43x31-s1
  fingerprint: 905de810ec512e03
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
    walls-.L.B:
    - turn-left
    walls-..RB:
    - turn-right
    walls-F.R.:
    - forward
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
    walls-...B:
    - turn-left
    walls-..R.:
    - forward
    walls-....:
    - turn-right
