# Four ABB YuMis along the two long sides of one long table, eight arms: on the west side (X = 0, facing
# east) YuMi w1 at Y = 0 and YuMi w2 at Y = 900 mm; on the east side (X = 1100 mm, facing west) YuMi e1
# across from w1 and e2 across from w2. Each robot's right arm works its own stretch of the table toward
# -Y, its left arm toward +Y. Arms share cells with their robot's other arm, with the arm across the
# table (the strip X = 500..600) and with the next robot's arm on the same side (Y = 350..550 between w1
# and w2, and between e1 and e2). Every arm holds its tool as the published YuMi does on its own robot:
# tool z down, tool x away from its robot (the east arms' turned 180 degrees about the vertical). Frame:
# the table, origin under w1's base frame (yumi_body), X toward the east side, Y along the table, mm.
# (w1's arms give the fields every arm shares, the others take them with `<<:`.)
schema: pickplan.cell/1
name: yumi_quad
robots:
  - &yumi
    name: abb_yumi
    urdf: package:yumi/yumi.urdf
    srdf: package:yumi/yumi.srdf
    prefix: w1_
    arms:
      - &right
        name: w1_right
        tool_frame: w1_yumi_tool_r
        controller: abb
        home_deg: [58, -63, -60, 47, -112, 76, -119]   # as in yumi.cell.yaml, which gives the reasons
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
      - &left
        name: w1_left
        tool_frame: w1_yumi_tool_l
        controller: abb
        home_deg: [-59, -65, 59, 47, 112, 77, 120]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
  - <<: *yumi
    prefix: w2_
    base_mm: [0, 900, 0]
    arms:
      - {<<: *right, name: w2_right, tool_frame: w2_yumi_tool_r}
      - {<<: *left, name: w2_left, tool_frame: w2_yumi_tool_l}
  - <<: *yumi
    prefix: e1_
    base_mm: [1100, 0, 0]
    base_rpy_deg: [0, 0, 180]
    arms:
      - {<<: *right, name: e1_right, tool_frame: e1_yumi_tool_r, tool_rpy_deg: [180, 0, 180]}
      - {<<: *left, name: e1_left, tool_frame: e1_yumi_tool_l, tool_rpy_deg: [180, 0, 180]}
  - <<: *yumi
    prefix: e2_
    base_mm: [1100, 900, 0]
    base_rpy_deg: [0, 0, 180]
    arms:
      - {<<: *right, name: e2_right, tool_frame: e2_yumi_tool_r, tool_rpy_deg: [180, 0, 180]}
      - {<<: *left, name: e2_left, tool_frame: e2_yumi_tool_l, tool_rpy_deg: [180, 0, 180]}
grid:
  x_mm: {start: 200, step: 100, count: 8}
  y_mm: {start: -450, step: 100, count: 19}
  layers_mm: [180, 310]
  table_z_mm: 110
table_top_mm: 0
tool_rpy_deg: [180, 0, 0]   # tool z down, tool x along the cell's X
joint_margin_deg: 2
