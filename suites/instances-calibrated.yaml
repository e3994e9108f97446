# The paper's three families (Hallway, Escape, RockSample) calibrated for hardness:
#   pomsat instances suites/instances-calibrated.yaml -o results/instances/calibrated \
#       --calibrate --solver kissat --window 1:10 --measure cpu --growth 1.5 --max-points 8 --certify -j 2
# walks each family's size (hallway free_cells, escape size, rocksample rocks) per configuration
# until kissat takes 1 to 10 seconds of CPU time, and keeps two SAT and two UNSAT instances per family, each
# SAT with its verified strategy and each UNSAT with a DRAT proof checked by dratify.
name: instances-calibrated
description: >-
  Almost-sure reachability with small strategies in the paper's benchmark families (Hallway,
  Escape, RockSample), their sizes calibrated so that kissat decides each instance in 1 to 10
  seconds of CPU time; the UNSAT instances are a strategy class too small to win (a blind controller on
  Hallway, three memory states of the paper's controller on Escape, deterministic memoryless
  strategies on RockSample), the SAT ones a class that wins (memoryless randomised).
limits: {time_s: 900, mem_mb: 6144}
instances:
  - {model: 'hallway:HW1', name: hallway}
  - {model: 'escape:3', name: escape}
  - {model: 'escape:4', name: escape-m3}
  - {model: 'rocksample:RS4', name: rocksample}
configurations:
  - {name: ml, solver: kissat, encoding: rank, strategy: memoryless, only: [hallway, escape, rocksample]}
  - {name: blind, solver: kissat, encoding: rank, strategy: fsc, memory: 1, controller: paper, only: [hallway]}
  - {name: fsc3, solver: kissat, encoding: rank, strategy: fsc, memory: 3, controller: paper, only: [escape-m3]}
  - {name: det-ml, solver: kissat, encoding: rank, strategy: memoryless, deterministic: true, only: [rocksample]}
