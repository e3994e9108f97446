# The baseline of suites/paper-speed-large.yaml, once: the paper configuration under minisat -no-pre.
# minisat needs more than 10 GB on the paper encoding of HW8 (k = 45) and HW9 (k = 50): 20 GB here,
# so run it with --jobs 1 on a 24 GB machine.
name: paper-speed-large-nopre
description: the larger paper questions, the paper configuration under minisat -no-pre (1 repetition)
limits: {time_s: 600, mem_mb: 20000}
repetitions: 1
instances:
  - {model: 'hallway:HW7', params: {k: 40}}
  - {model: 'hallway:HW8', params: {k: 45}}
  - {model: 'hallway:HW9', params: {k: 50}}
  - {model: 'escape:Escape9'}
  - {model: 'escape:Escape10'}
  - {model: 'escape:Escape11'}
  - {model: 'escape:Escape12'}
  - {model: 'rocksample:RS8'}
  - {model: 'rocksample:RS9'}
configurations:
  - {name: nopre-mu2, only: [hallway-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: $k}
  - {name: nopre-mu2rs, only: [rocksample-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 2, k: 8}
  - {name: nopre-mu5, only: [escape-*], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 5, k: 2}
  - {name: nopre-mu4, only: [escape-Escape9], solver: minisat-nopre, encoding: paper, controller: paper, strategy: fsc, memory: 4, k: 8}
