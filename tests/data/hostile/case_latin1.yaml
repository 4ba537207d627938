# A valid advect case but for one Latin-1 byte (0xE9) in the comment on line 3:
# refused as not UTF-8, naming line 3 and its byte column.
# café au lait
scene: advect
classes:
  - {name: fine, diameter_m: 2.6e-3}
  - {name: coarse, diameter_m: 5.2e-3}
mesh: {type: box, cells: [8, 8, 1], lower: [0, 0, 0], upper: [1, 1, 0.125]}
velocity: {type: uniform, value_m_s: [1.0, 0.0, 0.0]}
initial:
  background: [0.1, 0.2]
boundaries:
  xmin: {type: inflow, fractions: [0.2, 0.2]}
  xmax: {type: outflow}
time: {end_s: 0.05, output_interval_s: 0.05}
