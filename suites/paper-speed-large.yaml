# The larger SAT questions of the paper's families (its extra sizes for Escape and RockSample), for
# `pomsat report results/paper-speed --layout speed --also results/paper-speed-large --also
# results/paper-speed-large-nopre`: the class flags three times here, the paper configuration under
# minisat -no-pre once in paper-speed-large-nopre.yaml (160-400 s a run). Roles as in paper-speed.yaml.
name: paper-speed-large
description: the larger paper questions, class flags (3 repetitions) and minisat -no-pre (1)
limits: {time_s: 600, mem_mb: 10000}
repetitions: 3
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
  - {name: class-mu2, only: [hallway-*, rocksample-*], strategy: fsc, memory: 2, controller: paper, jobs: 2, prepass: true}
  - {name: class-mu5, only: [escape-*], strategy: fsc, memory: 5, controller: paper, jobs: 2, prepass: true}
  - {name: class-mu4, only: [escape-Escape9], strategy: fsc, memory: 4, controller: paper, jobs: 2, prepass: true}
