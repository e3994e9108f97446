# written by pomsat instances --calibrate: the candidates of one round (instances-calibrated.yaml)
name: instances-calibrated-calibration
description: calibration of instances-calibrated into the window 1:10 s
limits:
  time_s: 20.0
  mem_mb: 6144
instances:
- model: hallway:HW1,free_cells=1340
  name: hallway.free_cells-1340
  params: {}
- model: escape:3,size=5
  name: escape.size-5
  params: {}
- model: escape:4,size=6
  name: escape-m3.size-6
  params: {}
- model: rocksample:RS4,rocks=6
  name: rocksample.rocks-6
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
  - hallway.free_cells-1340
  - escape.size-5
  - rocksample.rocks-6
- name: blind.kissat
  solver: kissat
  encoding: rank
  controller: paper
  strategy: fsc
  memory: 1
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - hallway.free_cells-1340
- name: fsc3.kissat
  solver: kissat
  encoding: rank
  controller: paper
  strategy: fsc
  memory: 3
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - escape-m3.size-6
- name: det-ml.kissat
  solver: kissat
  encoding: rank
  controller: obs
  strategy: memoryless
  deterministic: true
  preprocess: true
  symmetry: true
  only:
  - rocksample.rocks-6
