# written by pomsat instances --calibrate: the candidates of one round (instances-calibrated.yaml)
name: instances-calibrated-calibration
description: calibration of instances-calibrated into the window 1:10 s
limits:
  time_s: 20.0
  mem_mb: 6144
instances:
- model: escape:3,size=7
  name: escape.size-7
  params: {}
configurations:
- name: ml.kissat
  solver: kissat
  encoding: rank
  controller: obs
  strategy: memoryless
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - escape.size-7
