name: "m3"
states:
- "s0"
- "V"
- "U"
- "G"
actions: ["a", "b"]
initial: "s0"
targets: ["G"]
avoid: []
observations:
  "s0": "o0"
  "V": "o1"
  "U": "o2"
  "G": "goal"
transitions:
  "s0": {"a": {"V": 1}, "b": {"U": 1}}
  "V": {"a": {"s0": "1/3", "U": "1/3", "G": "1/3"}, "b": {"s0": "1/3", "U": "1/3", "G": "1/3"}}
  "U": {"a": {"s0": "1/2", "U": "1/2"}, "b": {"s0": "1/2", "U": "1/2"}}
