model:
  name: rocksample-5
  fingerprint: f08adcd64088c3ef
class:
  kind: memoryless
  memory: 1
  controller: obs
  deterministic: false
initial_memory: m0
actions:
  m0:
    at00:
    - east
    - north
    - sample
    - south
    - west
    at01_good:
    - north
    - sample
    - south
    - west
    at01_bad:
    - east
    - north
    - south
    - west
    at02_good:
    - east
    - north
    - sample
    - west
    at02_bad:
    - east
    - north
    - south
    - west
    at10:
    - east
    - north
    - sample
    - west
    at11_good:
    - north
    - sample
    - west
    at11_bad:
    - east
    - north
    - south
    - west
    at12:
    - east
    - north
    - sample
    - south
    - west
    at20_good:
    - north
    - sample
    - south
    - west
    at20_bad:
    - north
    - south
    - west
    at21:
    - east
    - north
    - sample
    - south
    - west
    at22_good:
    - east
    - north
    - sample
    - south
    - west
    at22_bad:
    - east
    - north
    - south
    - west
