"""Tests of maze/board.py on real PyBullet: rolling physics, actuators, walls, holes, state."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from maze import Maze
from maze.board import BALLS, Board, BoardEvents

G = 9.81
DEG = math.pi / 180.0


@pytest.fixture(scope="module")
def open_maze() -> Maze:
    return Maze.named("open")


def _settle_metrics(trace: np.ndarray, target: float, dt: float) -> tuple[float, float, float]:
    """(90 % rise time s, 2 % settling time s, overshoot fraction) of a step response."""
    frac = trace / target
    t = np.arange(1, len(trace) + 1) * dt
    rise = t[np.argmax(frac >= 0.9)] if (frac >= 0.9).any() else math.inf
    outside = np.nonzero(np.abs(frac - 1.0) > 0.02)[0]
    settle = t[outside[-1] + 1] if len(outside) else t[0]
    if len(outside) and outside[-1] + 1 >= len(t):
        settle = math.inf
    return rise, settle, max(frac.max() - 1.0, 0.0)


def _step_response(board: Board, axis: int, deg: float = 5.0, n: int = 40) -> np.ndarray:
    board.reset((0.0, 0.0))
    cmd = np.zeros(2)
    cmd[axis] = deg * DEG
    board.set_command(cmd)
    return np.array([(board.step(), board.tilt()[axis])[1] for _ in range(n)])


@pytest.mark.parametrize("deg", [2.0, 5.0])
def test_held_tilt_rolls_at_five_sevenths_g_sin(open_maze, deg):
    with Board(open_maze, actuator="direct") as b:
        b.reset((-0.08, 0.0), tilt=(deg * DEG, 0.0))
        xs = np.array([(b.step(), b.ball_position())[1] for _ in range(40)])
        t = np.arange(1, 41) * b.dt
        window = slice(5, 40)  # the ball rolls freely in the middle of the empty board
        accel = 2.0 * np.polyfit(t[window], xs[window, 0], 2)[0]
        expected = 5.0 / 7.0 * G * math.sin(deg * DEG)
        assert accel == pytest.approx(expected, rel=0.10)
        assert np.abs(xs[:, 1]).max() < 1e-6  # no sideways drift


def test_resting_ball_stays_put_at_zero_tilt(open_maze):
    with Board(open_maze) as b:
        b.reset((0.03, -0.02))
        start = b.ball_position()
        for _ in range(500):
            b.step()
        assert np.linalg.norm(b.ball_position() - start) < 1e-3
        assert b.ball_height() == pytest.approx(b.ball.radius, abs=1e-4)


@pytest.mark.parametrize(("command", "axis", "sign"), [
    ((5.0, 0.0), 0, 1), ((-5.0, 0.0), 0, -1), ((0.0, 5.0), 1, 1), ((0.0, -5.0), 1, -1)])
def test_tilt_sign_convention(open_maze, command, axis, sign):
    with Board(open_maze) as b:
        b.reset((0.0, 0.0))
        b.set_command(np.array(command) * DEG)
        for _ in range(40):
            b.step()
        assert sign * b.tilt()[axis] == pytest.approx(5.0 * DEG, rel=0.02)
        moved = b.ball_position()
        assert sign * moved[axis] > 0.01  # ~0.611 m/s^2 for ~0.3 s: about 2-3 cm
        assert abs(moved[1 - axis]) < 1e-4


def test_pid_step_response_meets_spec_and_direct_is_faster(open_maze):
    target = 5.0 * DEG
    with Board(open_maze) as pid, Board(open_maze, actuator="direct") as direct:
        for axis in (0, 1):
            rise, settle, overshoot = _settle_metrics(_step_response(pid, axis), target, pid.dt)
            assert settle <= 0.15 + 1e-9
            assert overshoot < 0.10
            d_rise, d_settle, _ = _settle_metrics(_step_response(direct, axis), target, pid.dt)
            assert d_rise < rise
            assert d_settle < settle


def test_command_is_clipped_to_the_mechanical_limit(open_maze):
    with Board(open_maze, actuator="direct", max_angle_deg=10.0) as b:
        b.reset((0.0, 0.0))
        b.set_command((1.0, -1.0))  # 57 degrees asked
        for _ in range(30):
            b.step()
        np.testing.assert_allclose(b.tilt(), [10 * DEG, -10 * DEG], atol=0.2 * DEG)


def test_fast_swing_launches_an_off_axis_ball(open_maze):
    """A plate turning at w under a ball r from the axis throws it at w * r (PHYSICS.md)."""
    r = 0.09

    def swing(board: Board, commands) -> tuple[float, float, float]:
        board.reset((0.0, r))
        vz = h = w = 0.0
        for cmd in commands:
            board.set_command((0.0, cmd))
            board.step()
            vz = max(vz, board.client.getBaseVelocity(board.ball_id)[0][2])
            h = max(h, board.ball_height())
            w = max(w, abs(board.tilt_velocity()[1]))
        return vz, h, w

    # tilt[1] < 0 raises the +y edge, under the ball.
    with Board(open_maze, actuator="direct", max_speed=8.0) as fast:
        vz_fast, h_fast, w_fast = swing(fast, [-10 * DEG] * 30)
    with Board(open_maze) as slow:
        # The same swing over half a second, before the ball can reach a wall.
        vz_slow, h_slow, _ = swing(slow, np.linspace(0, -10 * DEG, 50).tolist())
    assert w_fast > 7.0
    assert vz_fast >= 0.8 * w_fast * r  # thrown with the plate's speed, ~0.7 m/s
    assert h_fast > fast.ball.radius + 0.01  # flies higher than 1 cm off the plate
    assert vz_slow < 0.1 * vz_fast
    assert h_slow < slow.ball.radius + 1e-3


def _wall_run(m: Maze, direction: int) -> tuple[tuple[int, int], int]:
    """The free cell with the longest free run along +x (direction 1) or -x (-1) to a wall."""
    best, best_len = None, -1
    for r, c in m.free_cells():
        k = 0
        while m.free[r, c + direction * (k + 1)]:
            k += 1
        if m.walls[r, c + direction * (k + 1)] and k > best_len:
            best, best_len = (int(r), int(c)), k
    return best, best_len


@pytest.mark.parametrize("name", [n for n in Maze.names() if not Maze.named(n).is_board])
def test_ball_driven_at_a_wall_stops_there_and_reports_contact(name):
    m = Maze.named(name)
    with Board(m, actuator="direct") as b:
        for direction in (1, -1):
            (r, c), run = _wall_run(m, direction)
            face = m.cell_to_world((r, c + direction * run))[0] + direction * m.cell_size / 2
            b.reset(m.cell_to_world((r, c)), tilt=(direction * b.max_angle, 0.0))
            contacts, impulse, furthest = 0, 0.0, -math.inf
            for _ in range(150):
                ev = b.step()
                contacts += ev.new_contacts
                impulse += ev.impulse
                furthest = max(furthest, direction * b.ball_position()[0])
                assert not ev.fell
            assert contacts >= 1
            assert impulse > 0
            # The centre never gets closer to the face than the radius (less a tiny overlap).
            assert furthest <= direction * face - b.ball.radius + 5e-4
            # Resting against the wall: the wall carries the weight's downhill part.
            static = b.ball.mass * G * math.sin(b.max_angle) * b.dt
            assert b.step().impulse == pytest.approx(static, rel=0.05)


def _in_free_space(m: Maze, xy: np.ndarray) -> bool:
    if not m.contains(xy):
        return False
    r, c = m.world_to_cell(xy)
    return not m.walls[r, c]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["classic", "large"])
def test_no_escape_under_bang_bang_tilts(name):
    m = Maze.named(name)
    rng = np.random.default_rng(7)
    free = m.free_cells()
    with Board(m) as b:
        for _ in range(100):
            b.reset(m.cell_to_world(free[rng.integers(len(free))]))
            cmd = rng.choice([-1.0, 1.0], size=2) * b.max_angle
            switch = rng.integers(20, 51, size=2)
            for k in range(300):
                for axis in (0, 1):
                    if k == switch[axis]:
                        cmd[axis] = -cmd[axis]
                        switch[axis] += rng.integers(20, 51)
                b.set_command(cmd)
                ev = b.step()
                if ev.in_hole:
                    break
                assert not ev.fell
                assert _in_free_space(m, b.ball_position()), (k, b.ball_position())
                assert b.ball_height() < b.ball.radius + b.wall_height / 2


def test_ball_rolling_over_a_hole_cell_falls_in_and_stays():
    """On a grid a hole is its cell: the ball drops once its centre is over the cell."""
    m = Maze.named("holes")
    hole = np.argwhere(m.holes)[0]  # (1, 4): two free cells to its left on row 1
    assert m.free[hole[0], hole[1] - 2] and m.free[hole[0], hole[1] - 1]
    left_edge = m.cell_to_world(hole)[0] - m.cell_size / 2
    with Board(m) as b:
        b.reset(m.cell_to_world((hole[0], hole[1] - 2)))
        b.set_command((3 * DEG, 0.0))
        xs, events = [], []
        for _ in range(150):
            events.append(b.step())
            xs.append(b.ball_position()[0])
        first = next(i for i, ev in enumerate(events) if ev.in_hole)
        assert all(ev.in_hole and not ev.fell for ev in events[first:])
        # Captured at the first step whose centre is past the cell's edge, not before.
        assert xs[first - 1] <= left_edge < xs[first]
        held = b.ball_position()
        assert b.ball_height() < 0
        b.set_command((-5 * DEG, 0.0))  # tilting away does not roll it back out
        for _ in range(50):
            assert b.step().in_hole
        assert np.linalg.norm(b.ball_position() - held) < 1e-9
        # A reset releases it again.
        b.reset(m.cell_to_world((hole[0], hole[1] - 2)))
        assert not b.step().in_hole
        assert b.ball_height() == pytest.approx(b.ball.radius, abs=1e-4)


def test_goal_flag(open_maze):
    with Board(open_maze, goal_radius=0.01) as b:
        b.reset((0.0, 0.0), goal_xy=(0.005, 0.0))
        assert b.step().on_goal
        b.reset((0.0, 0.0), goal_xy=(0.05, 0.0))
        assert not b.step().on_goal
        b.reset((0.0, 0.0))
        assert not b.step().on_goal


def _random_commands(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-8, 8, size=(n, 2)) * DEG


def test_save_restore_is_exact():
    m = Maze.named("classic")
    cmds = _random_commands(np.random.default_rng(3), 250)
    with Board(m) as b:
        b.reset(m.cell_to_world(m.free_cells()[5]))
        for cmd in cmds[:50]:
            b.set_command(cmd)
            b.step()
        state = b.save_state()

        def run() -> tuple[np.ndarray, list[BoardEvents]]:
            pos, evs = [], []
            for cmd in cmds[50:]:
                b.set_command(cmd)
                evs.append(b.step())
                pos.append(np.r_[b.ball_position(), b.tilt(), b.ball_velocity()])
            return np.array(pos), evs

        first, ev1 = run()
        b.restore_state(state)
        second, ev2 = run()
    np.testing.assert_array_equal(first, second)
    assert ev1 == ev2
    assert sum(ev.new_contacts for ev in ev1) > 0  # the run did hit walls


def test_two_boards_are_independent_and_deterministic():
    m = Maze.named("classic")
    cmds = _random_commands(np.random.default_rng(4), 200)
    start = m.cell_to_world(m.free_cells()[10])
    with Board(m) as a, Board(m) as b:
        a.reset(start)
        b.reset(start)
        ta, tb = [], []
        for i, cmd in enumerate(cmds):
            a.set_command(cmd)
            ta.append(np.r_[a.step().impulse, a.ball_position()])
            if i % 2 == 0:  # b lags behind a, stepping in bursts
                continue
            for c in (cmds[i - 1], cmd):
                b.set_command(c)
                tb.append(np.r_[b.step().impulse, b.ball_position()])
    np.testing.assert_array_equal(np.array(ta), np.array(tb))


def test_balloon_drag_slows_it_as_predicted(open_maze):
    balloon = BALLS["balloon"]
    assert balloon.drag > 0
    speeds = {}
    for spec in (balloon, replace(balloon, drag=0.0)):
        with Board(open_maze, ball=spec, actuator="direct") as b:
            b.reset((-0.1, 0.0), tilt=(10 * DEG, 0.0))
            speeds[spec.drag] = np.array([(b.step(), b.ball_velocity()[0])[1] for _ in range(35)])
    v = speeds[balloon.drag]
    # Rolling shell: a force at the centre decelerates it by F / (m (1 + 2/3)).
    predicted = np.sum(balloon.drag * v**2 / (balloon.mass * (1 + balloon.inertia_factor))) * 0.01
    assert speeds[0.0][-1] - v[-1] == pytest.approx(predicted, rel=0.25)


def test_camera_shows_walls_plate_and_goal(open_maze):
    with Board(open_maze) as b:
        b.reset((0.0, 0.0), goal_xy=(0.06, 0.06))
        img = b.camera_image(128, 128)
        assert img.shape == (128, 128, 3) and img.dtype == np.uint8
        # Centred, +x right, +y up, at the camera's own field of view (board, frame, markers).
        half = b.camera.distance * math.tan(math.radians(b.camera.fov_deg(128, 128)) / 2)
        px_per_m = 64 / half

        def pixel(x: float, y: float) -> np.ndarray:
            return img[int(64 - y * px_per_m), int(64 + x * px_per_m)].astype(int)

        wall, plate, goal = pixel(0.13, 0.0), pixel(-0.06, -0.06), pixel(0.06, 0.06)
        assert plate.sum() > wall.sum() + 100
        g = goal
        assert g[1] > g[0] + 60 and g[1] > g[2] + 60


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"ball": "lead"}, "unknown ball preset 'lead'; known: steel, glass, wood, balloon"),
    ({"actuator": "servo"}, "unknown actuator 'servo'"),
    ({"substeps": 0}, "substeps must be a positive int"),
    ({"substeps": 2.5}, "substeps must be a positive int"),
    ({"dt": -0.01}, "dt must be a positive number"),
])
def test_bad_construction_arguments(open_maze, kwargs, match):
    with pytest.raises(ValueError, match=match):
        Board(open_maze, **kwargs)


def test_bad_commands_and_positions():
    m = Maze.named("holes")
    with Board(m) as b:
        with pytest.raises(ValueError, match="command"):
            b.set_command((float("nan"), 0.0))
        with pytest.raises(ValueError, match="command"):
            b.set_command((0.1,))
        with pytest.raises(ValueError, match="is on a wall"):
            b.reset(m.cell_to_world((0, 0)))  # the border wall
        with pytest.raises(ValueError, match="is over a hole"):
            b.reset(m.cell_to_world(np.argwhere(m.holes)[0]))
        with pytest.raises(ValueError, match="overlaps a wall"):
            b.reset(m.cell_to_world((1, 1)) - (0.008, 0.0))  # 2 mm from the left wall
        with pytest.raises(ValueError, match="ball_xy .* is outside the playing area"):
            b.reset((1.0, 0.0))  # off the board


def test_every_wall_box_and_hole_disc_is_built():
    """PyBullet's shape arrays keep only 16 shapes; the board's URDF compound keeps them all."""
    walls = [(-0.1 + 0.012 * i, -0.09, -0.096 + 0.012 * i, -0.07) for i in range(17)]
    walls += [(-0.1 + 0.012 * i, 0.07, -0.096 + 0.012 * i, 0.09) for i in range(17)]
    holes = [(-0.1 + 0.01 * i, 0.0 + 0.02 * (i % 2), 0.004) for i in range(21)]
    m = Maze.from_geometry((0.24, 0.2), walls, holes)
    with Board(m) as b:
        c = b.client
        boxes = c.getCollisionShapeData(b.board_id, 2)  # the walls link
        assert len(boxes) == len(walls) + 4 == len(b.wall_boxes)  # walls and the frame
        discs = [v for v in c.getVisualShapeData(b.board_id) if v[2] == c.GEOM_CYLINDER]
        assert len(discs) == len(holes)
        # The 17th box still stops the ball rolling down onto it.
        cx = (walls[16][0] + walls[16][2]) / 2
        b.reset((cx, -0.05))
        b.set_command((0.0, -5 * DEG))
        for _ in range(150):
            b.step()
        assert b.ball_position()[1] > walls[16][3] + b.ball.radius - 1e-3
