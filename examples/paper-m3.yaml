# The paper's perfect-information MDP M3 (appendix; also the example of docs/interfaces.md).
# At s0 action a leads to V and action b to U. From V the next state is U, s0 or G with
# probability 1/3 each; from U it is U or s0 with probability 1/2 each (whatever the action).
# Playing a at s0 reaches G almost surely; playing only b never reaches G.
# Expected answer: winning, with a strategy that plays `a` at s0.
name: m3
states: [s0, V, U, G]
actions: [a, b]
initial: s0
targets: [G]
avoid: []
observations: {s0: o0, V: o1, U: o2, G: goal}
transitions:
  s0: {a: {V: 1}, b: {U: 1}}
  V:  {a: {U: 1/3, s0: 1/3, G: 1/3}, b: {U: 1/3, s0: 1/3, G: 1/3}}
  U:  {a: {U: 1/2, s0: 1/2}, b: {U: 1/2, s0: 1/2}}
