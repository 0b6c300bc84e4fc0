"""JSBSim as the judge of flyability: fly a planned route with a real flight-dynamics model.

Optional (``pip install rfppo[jsbsim]``). A route (points in the terrain's metric frame, z above
sea level) is flown by JSBSim's model of the preset's aircraft (``B747`` for large-transport,
``C130`` for medium-transport) under an autopilot of ours:

* lateral: L1 guidance on the route's polyline (Park, Deyst & How 2004) commands a bank angle
  within the preset's limit; the bank is held by aileron with roll-rate damping, sideslip is
  held at zero by rudder;
* vertical: flight-path-angle hold: the route's own climb angle plus a correction for the height
  error, tracked through a pitch-rate loop (with the coordinated-turn pitch rate fed forward);
* speed: throttle (and speed brakes when idle is not enough) hold the preset's speed.

JSBSim flies over a flat sea-level earth at the equator; positions are mapped to the route's
frame (x east, y north) and heights above the real terrain come from rfppo's own Terrain.

JSBSim 1.3.3's ``C130`` drives its propellers from a turbine (Aero-Matic output) that gives them
no power (36 lbf of thrust at full throttle); the judge flies a copy whose thrusters are JSBSim's
``direct`` thruster carrying the T56 turbine's thrust table (docs/model.md 9.1).
"""
from __future__ import annotations

import contextlib
import functools
import math
import os
import shutil
import sys
import tempfile
from dataclasses import dataclass

import numpy as np

from rfppo.jsbsim_record import FlightRecord

FOOT_M = 0.3048
POUND_FORCE_N = 4.4482216152605
GRAVITY = 9.80665
EARTH_EAST_RADIUS_M = 6378137.0   # WGS-84, at the equator
EARTH_NORTH_RADIUS_M = 6335439.0  # meridional radius of curvature at the equator

JSBSIM_MODELS = {"large-transport": "B747", "medium-transport": "C130"}


def _require_jsbsim():
    try:
        import jsbsim  # noqa: F401
    except ImportError as error:  # pragma: no cover - exercised only without the extra
        raise RuntimeError("JSBSim is not installed: pip install 'rfppo[jsbsim]'") from error
    jsbsim.FGJSBBase().debug_lvl = 0  # no banner on stdout
    return jsbsim


@functools.lru_cache(maxsize=None)
def jsbsim_root() -> str:
    """JSBSim's data folder, with the C130 repaired (direct thrusters); made once per process."""
    jsbsim = _require_jsbsim()
    installed = jsbsim.get_default_root_dir()
    root = tempfile.mkdtemp(prefix="rfppo-jsbsim-")
    for folder in ("engine", "systems"):
        os.symlink(os.path.join(installed, folder), os.path.join(root, folder))
    os.makedirs(os.path.join(root, "aircraft"))
    for model in os.listdir(os.path.join(installed, "aircraft")):
        source = os.path.join(installed, "aircraft", model)
        target = os.path.join(root, "aircraft", model)
        if model != "C130":
            os.symlink(source, target)
            continue
        os.makedirs(target)
        for name in os.listdir(source):
            shutil.copy(os.path.join(source, name), target)
        path = os.path.join(target, "C130.xml")
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(text.replace('thruster file="t56_prop"', 'thruster file="direct"'))
    return root


#: JSBSim's turbulence (atmosphere/turb-type 3: Milspec, a Dryden spectrum per MIL-F-8785C): the
#: severity's probability-of-exceedance index and the wind at 20 ft it is scaled by, as JSBSim's
#: FGWinds documents them (light 3 / 25 ft/s, moderate 4 / 50 ft/s, severe 6 / 75 ft/s).
TURBULENCE = {"light": (3, 25.0), "moderate": (4, 50.0), "severe": (6, 75.0)}


def start_trimmed(model: str, altitude_m: float, speed_m_s: float, heading_deg: float = 0.0,
                  climb_rad: float = 0.0, wind_en_m_s: tuple[float, float] = (0.0, 0.0)):
    """A JSBSim instance trimmed at this speed, altitude and climb angle (gear up, engines
    running, the model's own loading); raises ValueError when the model cannot trim there
    (beyond its thrust or lift)."""
    jsbsim = _require_jsbsim()
    fdm = jsbsim.FGFDMExec(jsbsim_root())
    fdm.set_debug_level(0)
    if not fdm.load_model(model):
        raise ValueError(f"JSBSim has no aircraft model {model!r}")
    fdm["ic/h-sl-ft"] = altitude_m / FOOT_M
    fdm["ic/vt-fps"] = speed_m_s / FOOT_M
    fdm["ic/gamma-deg"] = math.degrees(climb_rad)
    fdm["ic/psi-true-deg"] = heading_deg
    fdm["ic/lat-geod-deg"] = 0.0
    fdm["ic/long-gc-deg"] = 0.0
    fdm["ic/vw-east-fps"] = wind_en_m_s[0] / FOOT_M  # the air mass moves from the start: trimmed in it
    fdm["ic/vw-north-fps"] = wind_en_m_s[1] / FOOT_M
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["gear/gear-cmd-norm"] = 0.0
    fdm["gear/gear-pos-norm"] = 0.0
    try:
        with _quiet_stdout():  # JSBSim's trim reports its failures on stdout
            fdm["simulation/do_simple_trim"] = 1
    except Exception as error:  # JSBSim raises a bare TrimFailureException
        raise ValueError(f"JSBSim's {model} cannot trim at {speed_m_s} m/s, {altitude_m} m, "
                         f"climb {math.degrees(climb_rad):.2f} deg") from error
    return fdm


@contextlib.contextmanager
def _quiet_stdout():
    """File descriptor 1 to /dev/null for the duration (JSBSim's C++ writes there directly)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class Autopilot:
    """Speed, flight-path angle and bank loops on a JSBSim instance (gains for transports)."""

    def __init__(self, fdm, speed_m_s: float, max_bank_rad: float, substeps: int = 6, gamma_time_s: float = 2.0):
        self.fdm, self.speed, self.max_bank, self.substeps = fdm, speed_m_s, max_bank_rad, substeps
        self.gamma_time_s = gamma_time_s
        self.dt = fdm.get_delta_t() * substeps
        self.engines = _engine_count(fdm)
        self.throttle_trim = fdm["fcs/throttle-cmd-norm[0]"]
        self._pitch_integral = 0.0
        self._speed_integral = 0.0

    # ---- measured state
    def position(self) -> np.ndarray:
        f = self.fdm
        return np.array([f["position/long-gc-rad"] * EARTH_EAST_RADIUS_M,
                         f["position/lat-geod-rad"] * EARTH_NORTH_RADIUS_M, f["position/h-sl-meters"]])

    def airspeed(self) -> float:
        return self.fdm["velocities/vt-fps"] * FOOT_M

    def ground_velocity(self) -> tuple[float, float]:
        return self.fdm["velocities/v-east-fps"] * FOOT_M, self.fdm["velocities/v-north-fps"] * FOOT_M

    # ---- loops
    def hold_bank(self, bank_rad: float) -> None:
        f = self.fdm
        bank = max(-self.max_bank, min(self.max_bank, bank_rad))
        f["fcs/aileron-cmd-norm"] = _clip(2.0 * (bank - f["attitude/phi-rad"]) - 1.0 * f["velocities/p-rad_sec"])
        f["fcs/rudder-cmd-norm"] = _clip(-3.0 * f["aero/beta-rad"])

    def hold_flight_path(self, gamma_rad: float, gamma_rate_rad_s: float = 0.0) -> None:
        """Pitch-rate loop toward `gamma_rad`, with the commanded rate of change fed forward."""
        f = self.fdm
        bank = f["attitude/phi-rad"]
        turn_pitch_rate = GRAVITY / self.speed * math.sin(bank) * math.tan(bank)
        pitch_rate_error = ((gamma_rad - f["flight-path/gamma-rad"]) / self.gamma_time_s + gamma_rate_rad_s + turn_pitch_rate
                            - f["velocities/q-rad_sec"])
        self._pitch_integral = max(-0.5, min(0.5, self._pitch_integral + pitch_rate_error * self.dt))
        f["fcs/elevator-cmd-norm"] = _clip(-(3.0 * pitch_rate_error + 1.5 * self._pitch_integral))

    def hold_speed(self) -> float:
        """Throttle (speed brakes below idle) for the commanded speed; returns the throttle."""
        error = self.speed - self.airspeed()
        self._speed_integral = max(-20.0, min(20.0, self._speed_integral + error * self.dt))
        throttle = max(0.0, min(1.0, self.throttle_trim + 0.05 * error + 0.01 * self._speed_integral))
        self.set_throttle(throttle)
        self.fdm["fcs/speedbrake-cmd-norm"] = min(1.0, max(0.0, -0.2 * (error + 2.0))) if throttle <= 0 else 0.0
        return throttle

    def set_throttle(self, throttle: float) -> None:
        for k in range(self.engines):
            self.fdm[f"fcs/throttle-cmd-norm[{k}]"] = throttle

    def advance(self) -> None:
        for _ in range(self.substeps):
            self.fdm.run()


def _indexed_count(fdm, prefix: str, leaf: str) -> int:
    """How many `prefix[k]/leaf` properties the model has (engines, tanks)."""
    return sum(1 for line in fdm.query_property_catalog(leaf).splitlines() if line.startswith(prefix))


def _engine_count(fdm) -> int:
    return _indexed_count(fdm, "propulsion/engine", "/thrust-lbs")


def _tank_count(fdm) -> int:
    return _indexed_count(fdm, "propulsion/tank", "/contents-lbs")


def _clip(value: float) -> float:
    return max(-1.0, min(1.0, value))


@dataclass(frozen=True)
class ClimbMeasurement:
    speed_m_s: float
    altitude_m: float
    climb_rate_m_s: float   #: sustained, at full throttle with the speed held
    thrust_n: float         #: all engines, full throttle
    level_drag_n: float     #: thrust in trimmed level flight (= drag)
    weight_n: float


def measure_sustained_climb(model: str, speed_m_s: float, altitude_m: float,
                            window_m: float = 200.0) -> ClimbMeasurement:
    """Fly JSBSim's `model` at full throttle holding `speed_m_s` by pitch, from below
    `altitude_m`; the sustained climb rate is the rate of energy height h + V^2 / 2g (the
    specific excess power, so that what is left of the speed loop's transient does not count)
    while crossing altitude_m +- window_m."""
    level = start_trimmed(model, altitude_m, speed_m_s)
    drag = _total_thrust(level) * POUND_FORCE_N
    # Start in a steady climb near the limit (JSBSim's trim finds it), 30 s below the window.
    climb = 0.9 * _steepest_trimmed_climb(model, altitude_m, speed_m_s)
    fdm = start_trimmed(model, altitude_m - window_m - 30.0 * speed_m_s * math.sin(climb), speed_m_s,
                        climb_rad=climb)
    pilot = Autopilot(fdm, speed_m_s, max_bank_rad=0.0)
    weight = fdm["inertia/weight-lbs"] * POUND_FORCE_N
    pilot.set_throttle(1.0)
    speed_integral = 0.0
    entered = None
    thrusts = []
    for _ in range(int(900.0 / pilot.dt)):
        error = pilot.airspeed() - speed_m_s  # too fast: climb steeper
        speed_integral = max(-0.2, min(0.8, speed_integral + 0.004 * error * pilot.dt))
        pilot.hold_bank(0.0)
        pilot.hold_flight_path(climb + 0.02 * error + speed_integral)
        pilot.advance()
        t, h = fdm.get_sim_time(), fdm["position/h-sl-meters"]
        energy_height = h + pilot.airspeed() ** 2 / (2.0 * GRAVITY)
        if entered is None and h >= altitude_m - window_m:
            entered = (t, energy_height)
        if entered is not None:
            thrusts.append(_total_thrust(fdm, pilot.engines) * POUND_FORCE_N)
            if h >= altitude_m + window_m:
                rate = (energy_height - entered[1]) / (t - entered[0])
                return ClimbMeasurement(speed_m_s, altitude_m, rate, float(np.mean(thrusts)), drag, weight)
    raise RuntimeError(f"JSBSim's {model} did not climb through {altitude_m} m at {speed_m_s} m/s in 900 s")


def _steepest_trimmed_climb(model: str, altitude_m: float, speed_m_s: float) -> float:
    """The steepest climb angle (rad) JSBSim's trim can hold at this speed and altitude (to 0.1 deg)."""
    low, high = 0.0, 0.6
    for _ in range(10):
        middle = 0.5 * (low + high)
        try:
            fdm = start_trimmed(model, altitude_m, speed_m_s, climb_rad=middle)
            ok = fdm["fcs/throttle-cmd-norm[0]"] <= 1.0
        except ValueError:
            ok = False
        low, high = (middle, high) if ok else (low, middle)
    return low


def measure_turn_radius(model: str, speed_m_s: float, altitude_m: float, bank_rad: float,
                        seconds: float = 60.0) -> float:
    """Radius (m) of JSBSim's `model` in a level turn at `bank_rad`, speed held by throttle:
    ground speed over the mean heading rate, after 20 s to settle."""
    fdm = start_trimmed(model, altitude_m, speed_m_s)
    pilot = Autopilot(fdm, speed_m_s, max_bank_rad=abs(bank_rad))
    headings, speeds = [], []
    settle = int(20.0 / pilot.dt)
    for step in range(settle + int(seconds / pilot.dt)):
        pilot.hold_bank(bank_rad)
        pilot.hold_flight_path(0.02 * (altitude_m - fdm["position/h-sl-meters"]) / speed_m_s)
        pilot.hold_speed()
        pilot.advance()
        if step >= settle:
            east, north = pilot.ground_velocity()
            headings.append(math.atan2(east, north))
            speeds.append(math.hypot(east, north))
    rate = abs(np.diff(np.unwrap(headings)).mean()) / pilot.dt
    return float(np.mean(speeds) / rate)


def _total_thrust(fdm, engines: int | None = None) -> float:
    count = _engine_count(fdm) if engines is None else engines
    return sum(fdm[f"propulsion/engine[{k}]/thrust-lbs"] for k in range(count))


class _Polyline:
    """A route's horizontal polyline with arc length, and the projection of a point onto it
    (searched near the last projection, so that a route crossing itself is followed in order)."""

    def __init__(self, points: np.ndarray):
        self.points = points
        step = np.diff(points[:, :2], axis=0)
        self.length = np.maximum(np.hypot(step[:, 0], step[:, 1]), 1e-9)
        self.along = np.r_[0.0, np.cumsum(self.length)]
        self.segment = 0

    def project(self, x: float, y: float) -> tuple[float, int, float]:
        lo, hi = max(0, self.segment - 2), min(len(self.length), self.segment + 40)
        a = self.points[lo:hi, :2]
        ab = self.points[lo + 1:hi + 1, :2] - a
        t = np.clip(((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / (self.length[lo:hi] ** 2), 0.0, 1.0)
        distance = np.hypot(x - (a[:, 0] + t * ab[:, 0]), y - (a[:, 1] + t * ab[:, 1]))
        k = int(np.argmin(distance))
        self.segment = lo + k
        return float(distance[k]), self.segment, float(t[k])

    def climb_at(self, along: float) -> float:
        """The climb angle of the segment at arc length `along`."""
        along = min(max(along, 0.0), self.along[-1])
        i = min(int(np.searchsorted(self.along, along, side="right")) - 1, len(self.length) - 1)
        return math.atan2(self.points[i + 1, 2] - self.points[i, 2], self.length[i])

    def turn_rate_at(self, along: float, speed: float) -> float:
        """The route's heading rate (rad/s, counter-clockwise) around arc length `along` at `speed`."""
        i = min(max(int(np.searchsorted(self.along, along, side="right")) - 1, 1), len(self.length) - 2)
        d0 = self.points[i, :2] - self.points[i - 1, :2]
        d1 = self.points[i + 1, :2] - self.points[i, :2]
        turn = math.atan2(d0[0] * d1[1] - d0[1] * d1[0], d0 @ d1)
        return turn * speed / (0.5 * (self.length[i - 1] + self.length[i]))

    def point_at(self, along: float) -> np.ndarray:
        along = min(max(along, 0.0), self.along[-1])
        i = min(int(np.searchsorted(self.along, along, side="right")) - 1, len(self.length) - 1)
        t = (along - self.along[i]) / self.length[i]
        return self.points[i] + t * (self.points[i + 1] - self.points[i])


@dataclass(frozen=True)
class JudgeLimits:
    """What counts as flown: route-following errors, stall and overspeed, terrain contact."""
    cross_track_m: float = 200.0
    altitude_m: float = 100.0
    stall_alpha_deg: float = 13.0    #: angle of attack of CL_max in JSBSim's models (B747 13.2, C130 13.8)
    overspeed_factor: float = 1.2    #: airspeed above this x the preset's speed
    min_height_above_terrain_m: float = 0.0


BANK_MARGIN_DEG = 10.0  #: the autopilot may bank this much beyond the limit the planner used


def fly_route(route_xyz, aircraft, terrain=None, limits: JudgeLimits = JudgeLimits(),
              lookahead_s: float = 6.0, lead_s: float = 3.0, height_time_s: float = 8.0,
              gamma_time_s: float = 1.0, wind_en_m_s: tuple[float, float] = (0.0, 0.0),
              turbulence: str | None = None, seed: int = 1) -> dict:
    """Fly `route_xyz` (N x 3 points in the terrain's frame, z above sea level, about one
    flight step apart) with JSBSim's model of `aircraft` (an rfppo.Aircraft of a transport
    preset) at its speed and bank limit; errors against the route, the lowest height above
    `terrain` (rfppo.Terrain) flown, stalls (angle of attack above limits.stall_alpha_deg) and
    overspeeds. `flyable` when every limit holds and the aircraft reached the route's end.
    `wind_en_m_s`: a steady wind (m/s toward the east and the north) JSBSim flies in;
    `turbulence`: JSBSim's own Milspec turbulence of that severity (light, moderate, severe; its
    random stream seeded with `seed`)."""
    wind = tuple(float(w) for w in wind_en_m_s)
    if len(wind) != 2 or not all(math.isfinite(w) for w in wind) or math.hypot(*wind) > 100.0:
        raise ValueError(f"wind_en_m_s must be (east, north) m/s, at most 100 m/s, got {wind_en_m_s!r}")
    if turbulence not in (None, "none", *TURBULENCE):
        raise ValueError(f"unknown turbulence severity {turbulence!r} (none, {', '.join(TURBULENCE)})")
    name = getattr(aircraft, "name", str(aircraft))
    if name not in JSBSIM_MODELS:
        raise ValueError(f"no JSBSim model for aircraft {name!r} (judged: {', '.join(JSBSIM_MODELS)})")
    route = np.asarray(route_xyz, dtype=np.float64)
    if route.ndim != 2 or route.shape[1] != 3 or len(route) < 2 or not np.all(np.isfinite(route)):
        raise ValueError(f"a route is N >= 2 finite points (x, y, z), got shape {route.shape}")
    speed = aircraft.cruise_speed_m_s
    origin = route[0].copy()
    follower = _RouteFollower(route - np.array([origin[0], origin[1], 0.0]), speed, lookahead_s, lead_s,
                              height_time_s)
    first = follower.path.points[min(len(route) - 1, 3)] - follower.path.points[0]
    fdm = start_trimmed(JSBSIM_MODELS[name], origin[2], speed, math.degrees(math.atan2(first[0], first[1])),
                        wind_en_m_s=wind)
    if turbulence in TURBULENCE:
        severity, w20_fps = TURBULENCE[turbulence]
        fdm["atmosphere/randomseed"] = int(seed)  # once: the same gusts for the same seed
        fdm["atmosphere/turb-type"] = 3  # Milspec (Dryden)
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_fps
        fdm["atmosphere/turbulence/milspec/severity"] = severity
    pilot = Autopilot(fdm, speed, math.radians(aircraft.max_bank_deg + BANK_MARGIN_DEG), gamma_time_s=gamma_time_s)
    fuel = {k: fdm[f"propulsion/tank[{k}]/contents-lbs"] for k in range(_tank_count(fdm))}
    record = FlightRecord(terrain, origin)
    reached_end = False
    for step in range(int(3.0 * follower.path.along[-1] / speed / pilot.dt) + int(60.0 / pilot.dt)):
        x, y, h = pilot.position()
        reference = follower.steer(pilot, x, y, h)
        if reference is None:
            reached_end = True
            break
        record.add(pilot, x, y, h, reference, limits)
        if step % int(1.0 / pilot.dt) == 0:  # mass held as rfppo's model holds it
            for k, contents in fuel.items():
                fdm[f"propulsion/tank[{k}]/contents-lbs"] = contents
        pilot.advance()
    return record.verdict(JSBSIM_MODELS[name], fdm.get_sim_time(), reached_end, limits)


class _RouteFollower:
    """The autopilot's commands along a route (docs/model.md 9.1)."""

    def __init__(self, local_route: np.ndarray, speed: float, lookahead_s: float, lead_s: float,
                 height_time_s: float):
        self.path, self.speed = _Polyline(local_route), speed
        self.l1_distance, self.lead, self.height_time_s = speed * lookahead_s, speed * lead_s, height_time_s

    def steer(self, pilot: Autopilot, x: float, y: float, h: float):
        """Sets bank, flight path and throttle; returns the route's point abeam (cross-track
        distance first), or None past the route's end."""
        path, speed = self.path, self.speed
        distance, segment, t = path.project(x, y)
        along = path.along[segment] + t * path.length[segment]
        if along >= path.along[-1] - 1.0:
            return None
        reference = path.point_at(along)
        # lateral: L1 guidance toward the point lookahead_s ahead, plus the route's own turn
        # rate fed forward (clockwise positive, as the bank)
        target = path.point_at(along + self.l1_distance)
        east, north = pilot.ground_velocity()
        ground_speed = math.hypot(east, north)
        eta = (math.atan2(target[0] - x, target[1] - y) - math.atan2(east, north) + math.pi) % (2 * math.pi) - math.pi
        turn_rate = -path.turn_rate_at(along + self.lead, speed)
        lateral = 2.0 * ground_speed ** 2 * math.sin(eta) / self.l1_distance + ground_speed * turn_rate
        pilot.hold_bank(math.atan(lateral / GRAVITY))
        # vertical: the route's climb angle lead_s ahead (gamma lags pitch) and its rate of
        # change, plus the height error closed over height_time_s
        route_climb = path.climb_at(along + self.lead)
        climb_rate = path.climb_at(along + self.lead + speed) - route_climb
        correction = max(-0.1, min(0.1, (reference[2] - h) / (speed * self.height_time_s)))
        pilot.hold_flight_path(route_climb + correction, climb_rate)
        pilot.hold_speed()
        return distance, reference
