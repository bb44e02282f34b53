# Two ABB YuMis facing each other across one table, 1100 mm apart, four arms (the published study's
# Figure 1 group of robots, two of them): the west YuMi stands at the origin facing east (+X), the east
# YuMi at X = 1100 mm facing west. Each robot's right arm works the table's -Y half on its own side,
# its left arm the +Y half; the middle strip X = 500..600 is reached from both sides, so every arm
# shares cells with the arm across from it and with its own robot's other arm. Every arm holds its
# tool as the published YuMi does on its own robot: tool z down, tool x away from its robot (the east
# arms' tool turned 180 degrees about the vertical). Frame: the table, origin under the west
# robot's base frame (yumi_body), X toward the east robot, Y toward the west robot's left arm, mm.
schema: pickplan.cell/1
name: yumi_pair
robots:
  - name: abb_yumi
    urdf: package:yumi/yumi.urdf
    srdf: package:yumi/yumi.srdf
    prefix: w_
    arms:
      - name: w_right
        tool_frame: w_yumi_tool_r
        controller: abb
        home_deg: [58, -63, -60, 47, -112, 76, -119]   # as in yumi.cell.yaml, which gives the reasons
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
      - name: w_left
        tool_frame: w_yumi_tool_l
        controller: abb
        home_deg: [-59, -65, 59, 47, 112, 77, 120]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
  - name: abb_yumi
    urdf: package:yumi/yumi.urdf
    srdf: package:yumi/yumi.srdf
    prefix: e_
    base_mm: [1100, 0, 0]
    base_rpy_deg: [0, 0, 180]
    arms:
      - name: e_right
        tool_frame: e_yumi_tool_r
        controller: abb
        home_deg: [58, -63, -60, 47, -112, 76, -119]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
        tool_rpy_deg: [180, 0, 180]
      - name: e_left
        tool_frame: e_yumi_tool_l
        controller: abb
        home_deg: [-59, -65, 59, 47, 112, 77, 120]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286, 286]
        tool_rpy_deg: [180, 0, 180]
grid:
  x_mm: {start: 200, step: 100, count: 8}
  y_mm: {start: -450, step: 100, count: 10}
  layers_mm: [180, 310]
  table_z_mm: 110
table_top_mm: 0
tool_rpy_deg: [180, 0, 0]   # tool z down, tool x along the cell's X
joint_margin_deg: 2
