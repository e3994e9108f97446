# The answer path a user gets with only the class flags (pomsat solve --strategy fsc --memory N
# --controller paper: kissat, layered, k auto, two bounds raced with kissat's sat_partner, the
# memoryless pass first) against the paper's configuration (--encoding paper at the paper's k) under
# minisat and under minisat -no-pre, on every SAT question of the paper's three families.
# `pomsat report results/paper-speed --layout speed` gives the ratios per family: each
# configuration's role is its name up to the first '-' (class, nopre, minisat).
# Racing tasks use two cores: bench runs one task at a time on a two-core machine.
# The paper's plain-minisat Hallway questions reach any limit here (SatELite's preprocessing takes
# 90 of HW1's 91 s); they are in suites/paper.yaml (paper-mu2), not repeated here.
name: paper-speed
description: the class-flag answer path against the paper configuration under minisat and minisat -no-pre
limits: {time_s: 300, mem_mb: 10000}
repetitions: 3
instances:
  - {model: 'hallway:HW1', params: {k: 14}}
  - {model: 'hallway:HW2', params: {k: 16}}
  - {model: 'hallway:HW3', params: {k: 18}}
  - {model: 'hallway:HW4', params: {k: 22}}
  - {model: 'hallway:HW5', params: {k: 30}}
  - {model: 'hallway:HW6', params: {k: 35}}
  - {model: 'escape:Escape3'}
  - {model: 'escape:Escape4'}
  - {model: 'escape:Escape5'}
  - {model: 'escape:Escape6'}
  - {model: 'escape:Escape7'}
  - {model: 'escape:Escape8'}
  - {model: 'rocksample:RS4'}
  - {model: 'rocksample:RS5'}
  - {model: 'rocksample:RS6'}
  - {model: 'rocksample:RS7'}
configurations:
  # the class flags only, as pomsat solve runs them
  - {name: class-mu2, only: [hallway-*, rocksample-*], strategy: fsc, memory: 2, controller: paper, jobs: 2, prepass: true}
  - {name: class-mu5, only: [escape-*], strategy: fsc, memory: 5, controller: paper, jobs: 2, prepass: true}
  - {name: class-mu4, only: [escape-*], strategy: fsc, memory: 4, controller: paper, jobs: 2, prepass: true}
  # the paper's configuration under minisat -no-pre (the paper's Hallway times)
  - {name: nopre-mu2, only: [hallway-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: $k}
  - {name: nopre-mu2rs, only: [rocksample-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: 8}
  - {name: nopre-mu5, only: [escape-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 5, k: 2}
  - {name: nopre-mu4, only: [escape-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 4, k: 8}
  # the same under plain minisat (with its SatELite preprocessing), Escape and RockSample
  - {name: minisat-mu2rs, only: [rocksample-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: 8}
  - {name: minisat-mu5, only: [escape-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 5, k: 2}
  - {name: minisat-mu4, only: [escape-*], solver: minisat, encoding: paper, controller: paper, strategy: fsc, memory: 4, k: 8}
