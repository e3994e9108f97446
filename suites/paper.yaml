# The paper's three benchmark families at the paper's sizes (runners/data/paper-tables.csv), each run twice:
# the paper's configuration (minisat, --encoding paper, --controller paper, the paper's k and mu)
# and pomsat's best (kissat; rank where a complete "no" is wanted, layered with k auto where a
# strategy is sought), plus the explicit belief-support algorithm (the paper's "Explicit" column)
# and, for the record, obs-based memoryless strategies (the paper's mu = 1 is a blind strategy).
# The paper's limit was 30 minutes; this suite's is shorter (see limits) and the report says so.
name: paper
description: Chatterjee, Chmelik, Davies (AAAI 2016), Section 5, reproduced with pomsat
limits: {time_s: 120, mem_mb: 10000}
repetitions: 1
instances:
  - {model: 'hallway:HW1', params: {k: 14}}
  - {model: 'hallway:HW2', params: {k: 16}}
  - {model: 'hallway:HW3', params: {k: 18}}
  - {model: 'hallway:HW4', params: {k: 22}}
  - {model: 'hallway:HW5', params: {k: 30}}
  - {model: 'hallway:HW6', params: {k: 35}}
  - {model: 'hallway:HW7', params: {k: 40}}
  - {model: 'hallway:HW8', params: {k: 45}}
  - {model: 'hallway:HW9', params: {k: 50}}
  - {model: 'escape:Escape3', params: {k: 2}}
  - {model: 'escape:Escape4', params: {k: 2}}
  - {model: 'escape:Escape5', params: {k: 2}}
  - {model: 'escape:Escape6', params: {k: 2}}
  - {model: 'escape:Escape7', params: {k: 2}}
  - {model: 'escape:Escape8', params: {k: 2}}
  - {model: 'escape:Escape9', params: {k: 2}}
  - {model: 'escape:Escape10', params: {k: 2}}
  - {model: 'escape:Escape11', params: {k: 2}}
  - {model: 'escape:Escape12', params: {k: 2}}
  - {model: 'rocksample:RS4', params: {k: 8}}
  - {model: 'rocksample:RS5', params: {k: 8}}
  - {model: 'rocksample:RS6', params: {k: 8}}
  - {model: 'rocksample:RS7', params: {k: 8}}
  - {model: 'rocksample:RS8', params: {k: 8}}
  - {model: 'rocksample:RS9', params: {k: 8}}
configurations:
  # Hallway: the paper's UNSAT with mu = 1 and SAT with mu = 2, k per instance
  - {name: paper-mu1, only: [hallway-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 1, k: $k}
  - {name: paper-mu2, only: [hallway-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: $k}
  - {name: best-mu1, only: [hallway-*], solver: kissat, encoding: rank, controller: paper, strategy: fsc, memory: 1}
  - {name: best-mu2, only: [hallway-*], solver: kissat, encoding: layered, controller: paper, strategy: fsc, memory: 2, k: auto}
  # Escape: the paper's UNSAT with mu = 4 at k = 8 and SAT with mu = 5 at k = 2
  - {name: paper-mu4, only: [escape-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 4, k: 8}
  - {name: paper-mu5, only: [escape-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 5, k: 2}
  - {name: best-mu4, only: [escape-*], solver: kissat, encoding: layered, controller: paper, strategy: fsc, memory: 4, k: auto}
  - {name: best-mu5, only: [escape-*], solver: kissat, encoding: layered, controller: paper, strategy: fsc, memory: 5, k: auto}
  # RockSample: SAT with mu = 2 at k = 8
  - {name: paper-mu2-rs, only: [rocksample-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: 8}
  - {name: best-mu2-rs, only: [rocksample-*], solver: kissat, encoding: layered, controller: paper, strategy: fsc, memory: 2, k: auto}
  # every family: obs-based memoryless (complete) and the explicit algorithm
  - {name: best-memoryless, solver: kissat, encoding: rank, strategy: memoryless}
  - {name: explicit, explicit: true}
