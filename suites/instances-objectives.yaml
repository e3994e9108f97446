# Büchi, co-Büchi and safety questions as DIMACS instances: pomdps-reveal's examples with
# objectives given as the target spec objective:FORMULA (what --objective becomes), rank encoding.
name: instances-objectives
description: Almost-sure Büchi, co-Büchi and safety with small strategies, on pomdps-reveal's examples.
limits: {time_s: 60, mem_mb: 4096}
instances:
  - {model: ../tests/data/revealing_ltl-tiger.pomdp, name: tiger-gf, target: ["objective:GFp0 & G!p1"]}
  - {model: ../tests/data/revealing_ltl-corridor-easy.pomdp, name: corridor-gfgf, target: ["objective:GFp0 & GFp1"]}
  - {model: ../tests/data/revealing_ltl-corridor-easy.pomdp, name: corridor-fg, target: ["objective:FG p0"]}
  - {model: ../tests/data/revealing_ltl-tiger.pomdp, name: tiger-safe, target: ["objective:G !p1"]}
configurations:
  - {name: ml-rank, solver: kissat, encoding: rank, strategy: memoryless}
  - {name: fsc2-rank, solver: kissat, encoding: rank, strategy: fsc, memory: 2}
