"""Robot models of a cell with Pinocchio and coal: one chain per arm, inverse kinematics, collision checks.

Every robot of the cell is read from its URDF (names prefixed when a URDF
appears twice), placed at its base pose, and appended into one Pinocchio model
with one coal geometry model, plus the table as a box. URDF cylinders become
capsules of the same radius and length: URDF has no capsule, and capsules give
smooth, conservative distances for arm links.

Each arm is a reduced model holding only its own chain (root to tool frame),
the other joints locked at their home posture. Its geometry objects are split
into the arm's own moving links, the static environment (anything fixed to the
world: torso, bases, table) and other arms' links (ignored here: arm-arm
distances are the database's pair table, see pickplan.database.build).
least_distance measures two arms' posed link shapes against each other, the
pairs nearest by their bounding spheres first.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from pickplan.errors import InputError
from pickplan.scene.cell import ArmSpec, LoadedCell

IK_POSITION_TOL_M = 5e-4
IK_ROTATION_TOL_RAD = np.radians(0.5)
_IK_ITERATIONS = 120
_IK_STALL_WINDOW = 10
_IK_STALL_RATIO = 0.9
_IK_DAMPING = 1e-4
_IK_POSTURE_GAIN = 0.05  # pull toward the home posture in the task's null space
_TABLE_SIZE_M = (4.0, 4.0, 0.1)


@dataclass
class ArmChain:
    name: str
    robot: str  # the robot's model name (RobotSpec.name)
    controller: str
    model: pin.Model  # reduced: only this arm's chain moves
    data: pin.Data
    geom: pin.GeometryModel  # collision pairs = this arm's self-collision checks
    geom_data: pin.GeometryData
    tool: int  # frame id of the tool point
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    home: np.ndarray
    moving: list[int]  # geometry objects carried by this arm (for arm-arm distances)

    def can_reach(self, point: np.ndarray, rotation: np.ndarray | None = None) -> bool:
        """False when the point is farther from the first joint than the stretched-out chain: no IK needed.
        With the tool's rotation given, the last joint's origin is where that pose puts it, and it must lie
        within the stretched-out links alone."""
        pin.forwardKinematics(self.model, self.data, self.home)
        first = self.data.oMi[1].translation  # the first joint's origin does not move with the arm
        links = sum(np.linalg.norm(self.model.jointPlacements[j].translation) for j in range(2, self.model.njoints))
        strokes = sum(
            max(abs(lo), abs(hi))
            for lo, hi, j in zip(self.lower, self.upper, self.model.joints[1:])
            if "Prismatic" in j.shortname()
        )
        tool = self.model.frames[self.tool].placement
        if rotation is None:
            return bool(np.linalg.norm(point - first) <= links + strokes + np.linalg.norm(tool.translation) + 1e-3)
        last = point + rotation @ tool.inverse().translation  # the tool frame is fixed on the last joint
        return bool(np.linalg.norm(last - first) <= links + strokes + 1e-3)

    def tool_pose(self, q: np.ndarray) -> pin.SE3:
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.tool]

    def collides(self, q: np.ndarray) -> bool:
        """Self-collision, or a link against the torso, a base or the table."""
        return bool(pin.computeCollisions(self.model, self.data, self.geom, self.geom_data, q, True))

    def link_frames(self, q: np.ndarray) -> np.ndarray:
        """[moving, 4, 4] world poses of the arm's moving geometry objects at q, homogeneous."""
        pin.updateGeometryPlacements(self.model, self.data, self.geom, self.geom_data, q)
        return np.array([self.geom_data.oMg[g].homogeneous for g in self.moving])

    def solve_ik(
        self, target: pin.SE3, q0: np.ndarray, lower: np.ndarray, upper: np.ndarray, free_yaw: bool = False
    ) -> np.ndarray | None:
        """Damped least squares on the 6-D tool pose error, clamped to [lower, upper], leaning toward home
        in the null space; None when it does not converge. free_yaw: the target turns about its own z axis
        to the tool's present rotation at every iteration, so only the tool's position and z axis count."""
        q = np.clip(q0, lower, upper)
        best = np.inf
        damping = _IK_DAMPING * np.eye(6)
        for iteration in range(_IK_ITERATIONS):
            current = self.tool_pose(q)
            if free_yaw:
                target = pin.SE3(
                    target.rotation @ _nearest_yaw(target.rotation.T @ current.rotation), target.translation
                )
            error_pose = current.actInv(target)
            err = pin.log6(error_pose).vector
            squares = err * err
            if squares[:3].sum() < IK_POSITION_TOL_M**2 and squares[3:].sum() < IK_ROTATION_TOL_RAD**2:
                return q
            size = np.sqrt(squares.sum())
            if iteration % _IK_STALL_WINDOW == 0:
                if size > _IK_STALL_RATIO * best:
                    return None  # stuck against a limit or out of reach: no progress over the window
                best = min(best, size)
            jac = pin.computeFrameJacobian(self.model, self.data, q, self.tool, pin.LOCAL)
            jac = pin.Jlog6(error_pose.inverse()) @ jac
            # J^T (J J^T + damping)^-1 err, plus the pull toward home projected into the null space,
            # (I - J^T (J J^T + damping)^-1 J) pull: one solve for both.
            solved = np.linalg.solve(jac @ jac.T + damping, np.column_stack((err, jac)))
            pull = _IK_POSTURE_GAIN * (self.home - q)
            step = pull + jac.T @ (solved[:, 0] - solved[:, 1:] @ pull)
            q = np.minimum(np.maximum(q + _limit_step(step), lower), upper)
        return None


def link_shapes(arm: ArmChain) -> tuple[list, np.ndarray, np.ndarray]:
    """The arm's moving link shapes (arm.moving order), with the centres of their bounding spheres in
    the shapes' own frames [links, 3] and their radii [links], m."""
    shapes = [arm.geom.geometryObjects[g].geometry for g in arm.moving]
    for shape in shapes:
        shape.computeLocalAABB()
    return shapes, np.array([s.aabb_center for s in shapes]), np.array([s.aabb_radius for s in shapes])


def transforms(frames: np.ndarray) -> list[coal.Transform3s]:
    """Poses from ArmChain.link_frames as coal takes them."""
    return [coal.Transform3s(m[:3, :3], m[:3, 3]) for m in frames]


def sphere_centres(frames: np.ndarray, local: np.ndarray) -> np.ndarray:
    """[links, 3] world centres of the bounding spheres (local: link_shapes') of shapes posed at `frames`
    ([links, 4, 4], ArmChain.link_frames)."""
    return np.einsum("lij,lj->li", frames[:, :3, :3], local) + frames[:, :3, 3]


def least_distance(shapes_a, poses_a, shapes_b, poses_b, bound: np.ndarray, order=None) -> tuple[float, int]:
    """The least distance (m; negative where shapes overlap) between two arms' posed link shapes, and the
    link pair where it is (la * len(shapes_b) + lb). bound: per link pair in that numbering, a lower bound
    on its distance (centre distance less both bounding radii); coal measures the pairs in the order of
    their bounds (`order`, else their argsort) until the next bound reaches the least distance found."""
    order = np.argsort(bound) if order is None else order
    nb = len(shapes_b)
    request, result = coal.DistanceRequest(), coal.DistanceResult()
    best, at = np.inf, -1
    for link_pair in order:
        if bound[link_pair] >= best:
            break
        la, lb = divmod(int(link_pair), nb)
        result.clear()
        d = coal.distance(shapes_a[la], poses_a[la], shapes_b[lb], poses_b[lb], request, result)
        if d < best:
            best, at = d, int(link_pair)
    return best, at


def _nearest_yaw(relative: np.ndarray) -> np.ndarray:
    """The rotation about z nearest (Frobenius) to `relative`."""
    yaw = np.arctan2(relative[1, 0] - relative[0, 1], relative[0, 0] + relative[1, 1])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _limit_step(step: np.ndarray, largest: float = 0.3) -> np.ndarray:
    # Long Newton steps far from the solution overshoot into the joint limits.
    size = np.abs(step).max()
    return step if size <= largest else step * (largest / size)


def load_arms(loaded: LoadedCell) -> dict[str, ArmChain]:
    """Build the cell's Pinocchio/coal model and one ArmChain per arm, in cell order."""
    cell = loaded.cell
    model, geom = pin.Model(), pin.GeometryModel()
    disabled: set[frozenset[str]] = set()
    owner: dict[str, tuple[str, ArmSpec]] = {}
    # appendModel reorders the geometry objects already in the model (the world-fixed ones first), so each
    # object is attributed to its robot by the frame carrying it, whose name is unique in the cell.
    robot_of_frame: dict[str, str] = {}
    for number, robot in enumerate(cell.robots):
        path = loaded.resolve(robot.urdf)
        xml = _prefixed_urdf(path, robot.prefix)
        try:
            robot_model = pin.buildModelFromXML(xml)
            robot_geom = pin.buildGeomFromUrdfString(robot_model, xml, pin.COLLISION)
        except (RuntimeError, ValueError) as exc:
            raise InputError(f"{path}: Pinocchio cannot build a model from this URDF ({_first_line(exc)})") from None
        _cylinders_to_capsules(robot_geom)
        label = f"robots[{number}] ({robot.name})"
        frames = [f.name for f in robot_model.frames if f.name != "universe"]
        repeated = next((f for f in frames if f in robot_of_frame), None)
        if repeated:
            raise InputError(
                f"{loaded.origin}: {label} repeats the link or joint name '{repeated}' of "
                f"{robot_of_frame[repeated]}: give each robot its own prefix"
            )
        robot_of_frame.update(dict.fromkeys(frames, label))
        base = pin.SE3(pin.rpy.rpyToMatrix(*np.radians(robot.base_rpy_deg)), np.array(robot.base_mm) / 1000)
        model, geom = pin.appendModel(model, robot_model, geom, robot_geom, 0, base)
        if robot.srdf:
            disabled |= _srdf_disabled_pairs(loaded.resolve(robot.srdf), robot.prefix)
        for arm in robot.arms:
            owner[arm.name] = (robot.name, arm)
    _add_table(geom, cell.table_top_mm / 1000)

    chains = {}
    for name, (_, spec) in owner.items():
        if not model.existFrame(spec.tool_frame):
            raise InputError(
                f"{loaded.origin}: arm {name}: tool_frame '{spec.tool_frame}' is not a link or frame "
                "of any robot in the cell"
            )
        joint = model.frames[model.getFrameId(spec.tool_frame)].parentJoint
        chains[name] = [j for j in model.supports[joint] if j != 0]
        if not chains[name]:
            raise InputError(f"{loaded.origin}: arm {name}: tool_frame '{spec.tool_frame}' is fixed to the world")
    taken = [j for chain in chains.values() for j in chain]
    if len(taken) != len(set(taken)):
        raise InputError(f"{loaded.origin}: two arms share joints: every arm needs its own chain to its tool frame")

    reference = _home_configuration(loaded, model, owner, chains)
    robot_of_object = [robot_of_frame.get(model.frames[o.parentFrame].name) for o in geom.geometryObjects]
    _check_robots_apart(loaded, model, geom, robot_of_object, reference)
    return {name: _arm_chain(loaded, model, geom, reference, chains, name, owner[name], disabled) for name in owner}


def _arm_chain(loaded, model, geom, reference, chains, name, owner, disabled) -> ArmChain:
    robot_name, spec = owner
    chain = chains[name]
    locked = [j for j in range(1, model.njoints) if j not in chain]
    reduced, reduced_geom = pin.buildReducedModel(model, geom, locked, reference)
    # appendModel pairs every object of one robot with every object of the next: without this, an arm
    # would be checked against the other robot's arm frozen at its home posture.
    reduced_geom.removeAllCollisionPairs()
    # Which full-model joint carries each geometry object: 0 = the world (static environment).
    carrier = {o.name: o.parentJoint for o in geom.geometryObjects}
    link_of = {o.name: model.frames[o.parentFrame].name for o in geom.geometryObjects}
    moving = [g for g, o in enumerate(reduced_geom.geometryObjects) if carrier[o.name] in chain]
    static = [g for g, o in enumerate(reduced_geom.geometryObjects) if carrier[o.name] == 0]
    objects = reduced_geom.geometryObjects

    def adjacent(a: int, b: int) -> bool:
        ja, jb = carrier[objects[a].name], carrier[objects[b].name]
        return ja == jb or model.parents[ja] == jb or model.parents[jb] == ja

    def allowed(a: int, b: int) -> bool:
        return not adjacent(a, b) and frozenset((link_of[objects[a].name], link_of[objects[b].name])) not in disabled

    pairs = [(m, s) for m in moving for s in static if allowed(m, s)]
    pairs += [(a, b) for n, a in enumerate(moving) for b in moving[n + 1 :] if allowed(a, b)]
    for a, b in pairs:
        reduced_geom.addCollisionPair(pin.CollisionPair(a, b))
    idx = [model.joints[j].idx_q for j in chain]
    return ArmChain(
        name=name,
        robot=robot_name,
        controller=spec.controller,
        model=reduced,
        data=reduced.createData(),
        geom=reduced_geom,
        geom_data=pin.GeometryData(reduced_geom),
        tool=reduced.getFrameId(spec.tool_frame),
        joint_names=tuple(model.names[j] for j in chain),
        lower=reduced.lowerPositionLimit.copy(),
        upper=reduced.upperPositionLimit.copy(),
        velocity=reduced.velocityLimit.copy(),
        home=reference[idx].copy(),
        moving=moving,
    )


def _home_configuration(loaded, model, owner, chains) -> np.ndarray:
    q = pin.neutral(model)
    for name, (_, spec) in owner.items():
        joints = chains[name]
        if any(model.joints[j].nq != 1 for j in joints):
            raise InputError(
                f"{loaded.origin}: arm {name}: only revolute and prismatic joints are supported "
                "(a continuous or multi-DoF joint is in the chain)"
            )
        idx = [model.joints[j].idx_q for j in joints]
        lower, upper = model.lowerPositionLimit[idx], model.upperPositionLimit[idx]
        if spec.home_deg is None:
            q[idx] = (lower + upper) / 2
        elif len(spec.home_deg) != len(joints):
            raise InputError(
                f"{loaded.origin}: arm {name}: home_deg has {len(spec.home_deg)} values, "
                f"the chain to {spec.tool_frame} has {len(joints)} joints"
            )
        else:
            q[idx] = np.radians(spec.home_deg)
            if np.any(q[idx] < lower) or np.any(q[idx] > upper):
                raise InputError(f"{loaded.origin}: arm {name}: home_deg lies outside the joint limits")
    return q


def _prefixed_urdf(path: Path, prefix: str) -> str:
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise InputError(f"{path}: cannot read URDF ({exc.strerror})") from None
    except ET.ParseError as exc:
        raise InputError(f"{path}:{exc.position[0]}: URDF is not well-formed XML ({exc.msg.split(':')[0]})") from None
    if root.tag != "robot":
        raise InputError(f"{path}: not a URDF (the root element is <{root.tag}>, expected <robot>)")
    if prefix:
        for element in root.iter():
            if element.tag in ("link", "joint") and "name" in element.attrib:
                element.set("name", prefix + element.get("name"))
            elif element.tag in ("parent", "child") and "link" in element.attrib:
                element.set("link", prefix + element.get("link"))
            elif element.tag == "mimic" and "joint" in element.attrib:
                element.set("joint", prefix + element.get("joint"))
    return ET.tostring(root, encoding="unicode")


def _srdf_disabled_pairs(path: Path, prefix: str) -> set[frozenset[str]]:
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise InputError(f"{path}: cannot read SRDF ({exc})") from None
    return {
        frozenset((prefix + e.get("link1", ""), prefix + e.get("link2", ""))) for e in root.iter("disable_collisions")
    }


def _cylinders_to_capsules(geom: pin.GeometryModel) -> None:
    for obj in geom.geometryObjects:
        if isinstance(obj.geometry, coal.Cylinder):
            obj.geometry = coal.Capsule(obj.geometry.radius, 2 * obj.geometry.halfLength)


def _add_table(geom: pin.GeometryModel, top_m: float) -> None:
    placement = pin.SE3(np.eye(3), np.array([0.0, 0.0, top_m - _TABLE_SIZE_M[2] / 2]))
    geom.addGeometryObject(pin.GeometryObject("table", 0, 0, placement, coal.Box(*_TABLE_SIZE_M)))


def _check_robots_apart(loaded, model, geom, robot_of_object, reference) -> None:
    """Different robots must not overlap at their home postures: that is a base placement error."""
    data, gdata = model.createData(), pin.GeometryData(geom)
    pin.updateGeometryPlacements(model, data, geom, gdata, reference)
    objects = geom.geometryObjects
    request, result = coal.CollisionRequest(), coal.CollisionResult()
    for a, robot_a in enumerate(robot_of_object):
        for b in range(a + 1, len(robot_of_object)):
            if robot_a is None or robot_of_object[b] in (None, robot_a):  # (None: the table)
                continue
            result.clear()
            if coal.collide(
                objects[a].geometry, _tf(gdata.oMg[a]), objects[b].geometry, _tf(gdata.oMg[b]), request, result
            ):
                raise InputError(
                    f"{loaded.origin}: robots {robot_a} and {robot_of_object[b]} are placed inside "
                    f"each other ({objects[a].name} overlaps {objects[b].name} at the home postures): "
                    "check base_mm"
                )


def _tf(placement: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(placement.rotation, placement.translation)


def _first_line(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or ["unknown error"])[0]
