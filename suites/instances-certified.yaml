# A small certified family: every SAT status earned by a verified strategy (stored, stamped with its
# model), every UNSAT status by a DRAT proof checked by dratify (stored beside the CNF). Not
# calibrated for hardness: every instance here solves in seconds.
name: instances-certified
description: >-
  Almost-sure reachability with small strategies, certified: the paper's appendix examples, Escape
  and the twin corridors, memoryless randomised (rank, complete) and deterministic with one memory
  state (layered at the completeness bound); SAT answers carry their strategy, UNSAT answers a
  checked DRAT proof.
limits: {time_s: 300, mem_mb: 4096}
instances:
  - model: ../examples/paper-m1.yaml
  - model: ../examples/paper-m2.yaml
  - model: ../examples/paper-m3.yaml
  - model: escape:3
  - model: corridor:5
  - model: corridor:50
configurations:
  - {name: ml-rank, solver: kissat, encoding: rank, strategy: memoryless, certify: true}
  - {name: det-layered, solver: kissat, encoding: layered, memory: 1, deterministic: true, certify: true}
