model:
  name: paper-m1
  fingerprint: eaa400aea366f4b9
class:
  kind: fsc
  memory: 1
  controller: obs
  deterministic: true
initial_memory: m0
actions:
  m0:
    s0:
    - go
