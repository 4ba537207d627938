# The paper's complete example (Christakis et al. §3): a binary mixture discharged from a flat-bottomed bin in
# core flow, conveyed pneumatically through five 90-degree bends, then stored for 24 h in a
# polyethylene bag under a 40 C / 10 C day-night cycle. Each stage is an ordinary case file that
# also runs alone; `set:` overrides a stage's keys (e.g. coarser meshes), exactly like --set.
#
#   granflow run cases/process_chain.yaml            -> out/process_chain/{bin,conveyor,bag}/,
#                                                        summary.json, report.html
scene: process_chain
stages:
  bin: {case: paper_bin.yaml}
  conveyor: {case: paper_conveyor.yaml}
  bag: {case: paper_bag.yaml}
handoff:
  # The conveyor inlet is the bin's outlet product: `late_stage` (the paper's choice, §3.2: ~70 %
  # coarse / 30 % fine in the latter stages of discharge) or `mass_weighted` over the whole discharge.
  bin_product: late_stage
  # Bin classes onto the conveyor's five classes (paper §3.2: coarse into 5.2-3.9 mm, fines into 2.6-1.3 mm).
  class_map: {coarse: "5.2-3.9 mm", fine: "2.6-1.3 mm"}
