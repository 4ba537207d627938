scene: advect
classes: [{name: a, diameter_m: 1e-3}]
mesh: {type: line, cells: 4, x1: 1}
velocity: {type: uniform, value_m_s: [1, 0, 0]}
initial: {background: [0.1]}
time: {end_s: 0.1}
