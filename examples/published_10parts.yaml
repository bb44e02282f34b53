# The published 10-part instance (the authors' PDDL task files; the first N parts
# give their N-part instances) on the published RobotStudio database, which ships
# with pickplan (docs/database.md). Navigation mode 1: --planner optimal proves
# 88 steps in under a second of planning (docs/performance.md); --planner fast
# gives a few steps more, sooner.
schema: pickplan.scene/1
database:
  kind: published
mode: 1
arms:
  - {name: right, start_mm: [200, -350, 180]}
  - {name: left,  start_mm: [600, -150, 180]}
pieces:
  - {name: p1,  pick_mm: [300, -250], place_mm: [400, 450]}
  - {name: p2,  pick_mm: [300, 250],  place_mm: [400, -450]}
  - {name: p3,  pick_mm: [600, -50],  place_mm: [200, 350]}
  - {name: p4,  pick_mm: [600, 50],   place_mm: [200, -350]}
  - {name: p5,  pick_mm: [200, 450],  place_mm: [500, -250]}
  - {name: p6,  pick_mm: [200, -450], place_mm: [500, 250]}
  - {name: p7,  pick_mm: [600, 350],  place_mm: [300, -150]}
  - {name: p8,  pick_mm: [600, -350], place_mm: [300, 150]}
  - {name: p9,  pick_mm: [400, -250], place_mm: [500, 450]}
  - {name: p10, pick_mm: [400, 250],  place_mm: [300, -350]}
