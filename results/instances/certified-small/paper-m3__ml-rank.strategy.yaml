model:
  name: m3
  fingerprint: 12a12d4072c9bc60
class:
  kind: memoryless
  memory: 1
  controller: obs
  deterministic: false
initial_memory: m0
actions:
  m0:
    o0:
    - a
    - b
    o1:
    - a
    - b
    o2:
    - a
    - b
