model:
  name: m3
  fingerprint: 12a12d4072c9bc60
class:
  kind: fsc
  memory: 1
  controller: obs
  deterministic: true
initial_memory: m0
actions:
  m0:
    o0:
    - a
    o1:
    - b
    o2:
    - b
