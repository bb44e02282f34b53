# Three UR5e-type arms around one table (robots/ur5e/ur5e.urdf three times, its names prefixed): the
# west arm at the origin and the east arm 1000 mm east of it face each other across the table, as in
# ur5e_pair; the north arm stands 800 mm north of the table's middle (X = 500) and faces south across
# the table's +Y end. The west and east arms share the middle of the table, the north arm shares the
# north end with both. Frame: the table, origin under the west robot's base, X toward the east arm,
# Y toward the north arm, mm.
schema: pickplan.cell/1
name: ur5e_trio
robots:
  - name: ur5e
    urdf: package:ur5e/ur5e.urdf
    prefix: w_
    base_mm: [0, 0, 0]
    base_rpy_deg: [0, 0, 180]   # the UR arm works toward its base's -X: turn it to face east
    arms:
      - name: west
        tool_frame: w_tool0
        controller: ur
        home_deg: [0, -90, 90, -90, -90, 0]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286]   # as in ur5e_pair.cell.yaml, which gives the source
  - name: ur5e
    urdf: package:ur5e/ur5e.urdf
    prefix: e_
    base_mm: [1000, 0, 0]
    arms:
      - name: east
        tool_frame: e_tool0
        controller: ur
        home_deg: [0, -90, 90, -90, -90, 0]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286]
  - name: ur5e
    urdf: package:ur5e/ur5e.urdf
    prefix: n_
    base_mm: [500, 800, 0]
    base_rpy_deg: [0, 0, 90]   # facing south
    arms:
      - name: north
        tool_frame: n_tool0
        controller: ur
        home_deg: [0, -90, 90, -90, -90, 0]
        acceleration_deg_s2: [286, 286, 286, 286, 286, 286]
grid:
  x_mm: {start: 300, step: 100, count: 5}
  y_mm: {start: -300, step: 100, count: 9}
  layers_mm: [150, 250, 350]
  table_z_mm: 50
table_top_mm: 0
tool_rpy_deg: [180, 0, 0]
joint_margin_deg: 5
