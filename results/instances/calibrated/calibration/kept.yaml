# written by pomsat instances --calibrate: the instances kept from instances-calibrated.yaml
name: instances-calibrated
description: 'Almost-sure reachability with small strategies in the paper''s benchmark
  families (Hallway, Escape, RockSample), their sizes calibrated so that kissat decides
  each instance in 1 to 10 seconds of CPU time; the UNSAT instances are a strategy
  class too small to win (a blind controller on Hallway, three memory states of the
  paper''s controller on Escape, deterministic memoryless strategies on RockSample),
  the SAT ones a class that wins (memoryless randomised). Calibrated: each instance
  took its reference solver 1:10 s.'
limits:
  time_s: 900.0
  mem_mb: 6144
instances:
- model: escape:3,size=7
  name: escape.size-7
  params: {}
- model: escape:3,size=8
  name: escape.size-8
  params: {}
- model: escape:4,size=5
  name: escape-m3.size-5
  params: {}
- model: hallway:HW1,free_cells=1340
  name: hallway.free_cells-1340
  params: {}
- model: hallway:HW1,free_cells=893
  name: hallway.free_cells-893
  params: {}
- model: hallway:HW1,free_cells=2010
  name: hallway.free_cells-2010
  params: {}
- model: hallway:HW1,free_cells=3015
  name: hallway.free_cells-3015
  params: {}
- model: rocksample:RS4,rocks=5
  name: rocksample.rocks-5
  params: {}
- model: rocksample:RS4,rocks=7
  name: rocksample.rocks-7
  params: {}
- model: rocksample:RS4,rocks=8
  name: rocksample.rocks-8
  params: {}
configurations:
- name: ml
  solver: kissat
  encoding: rank
  controller: obs
  strategy: memoryless
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - escape.size-7
  - escape.size-8
  - hallway.free_cells-1340
  - hallway.free_cells-893
  - rocksample.rocks-5
- name: fsc3
  solver: kissat
  encoding: rank
  controller: paper
  strategy: fsc
  memory: 3
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - escape-m3.size-5
- name: blind
  solver: kissat
  encoding: rank
  controller: paper
  strategy: fsc
  memory: 1
  deterministic: false
  preprocess: true
  symmetry: true
  only:
  - hallway.free_cells-2010
  - hallway.free_cells-3015
- name: det-ml
  solver: kissat
  encoding: rank
  controller: obs
  strategy: memoryless
  deterministic: true
  preprocess: true
  symmetry: true
  only:
  - rocksample.rocks-7
  - rocksample.rocks-8
