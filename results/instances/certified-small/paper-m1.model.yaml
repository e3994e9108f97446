name: "paper-m1"
states:
- "s0"
- "G"
actions: ["go"]
initial: "s0"
targets: ["G"]
avoid: []
observations:
  "s0": "s0"
  "G": "G"
transitions:
  "s0": {"go": {"s0": "1/2", "G": "1/2"}}
