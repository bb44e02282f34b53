# The published 2-part instance on the published RobotStudio database, navigation mode 2 (planar
# moves with diagonals); optimal makespan 25 steps (mode 1: 28, mode 4: 24, as published).
# The database is the published RobotStudio study, which ships with pickplan
# (docs/database.md); yumi_2parts.yaml is the same scene on the computed database.
schema: pickplan.scene/1
database:
  kind: published
min_distance_mm: 50
mode: 2
swaps: forbid
step_duration_s: 0.5
arms:
  - {name: right, start_mm: [200, -350, 180]}
  - {name: left,  start_mm: [600, -150, 180]}
pieces:
  - {name: p1, pick_mm: [300, -250], place_mm: [400, 450]}
  - {name: p2, pick_mm: [300, 250],  place_mm: [400, -450]}
