"""Flying the package's policies in BlueSky, TU Delft's open air-traffic simulator (``bluesky-simulator``, the
optional ``[bluesky]`` extra): an independent check of the dynamics and of the metrics.

The package keeps everything but the motion. Each episode is spawned by the package's engine, seed for seed as
``eval`` spawns it, and each aircraft becomes a BlueSky aircraft at that position, heading and speed. At every
step the observation is the package's own, built from BlueSky's state; the policy's turn rate and acceleration
become a heading and a speed target one step ahead (the autopilot's HDG and SPD); BlueSky's autopilot and
performance model fly them (a bank-limited turn, the type's acceleration and speed envelope); the flown state
comes back to :meth:`~corridorsb3.sim.engine.Fleet.step_to`, which applies the package's gates, metering and
arrivals. An aircraft that arrives is deleted from BlueSky (arrived aircraft are invisible in the package too).

Geometry: the layout's metres lie on an equirectangular tangent plane at ``ref_lat_deg, ref_lon_deg``, x east
and y north, with BlueSky's Earth radius. BlueSky moves aircraft and measures distances with the same
flat-Earth formulas about the local latitude, so at the default reference on the equator the two agree to
about 1e-7 of a distance; farther north they differ by about ``tan(lat) * (y / R)`` of a distance.

Separation: BlueSky's state-based conflict detection, with its protected zone at the package's separation
(``ZONER``), runs at every sample; its loss-of-separation pairs are recorded
(:attr:`~corridorsb3.analysis.trajectories.Trajectories.simulator_los`) so that the package's metric can be
checked against them (:func:`~corridorsb3.analysis.crosscheck.los_agreement`). ``resolution="mvp"`` turns on
BlueSky's own Modified Voltage Potential resolution (``RESO MVP``, horizontal only), with the look-ahead and
margin of the package's ``mvp`` layer; ``intervened`` then marks the steps in which it steered an aircraft.

BlueSky is a set of module-level singletons, so one process holds one BlueSky: :func:`start` initialises it once
(in ``workdir``, or in a temporary folder removed at exit: nothing goes to ``~/bluesky``) and every
:class:`BlueSkyWorld` flies in it: the episodes of a batch side by side, at least 100 km apart, so that one BlueSky
step and one policy call serve them all.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..analysis.evaluation import World
from ..control.deconfliction import MVP
from ..sim.dynamics import scale_action
from ..sim.engine import PADDED_GOAL_M, Fleet
from ..sim.geometry import wrap_angle
from ..sim.step_result import StepResult

#: The most bytes of BlueSky's loss-of-separation record (:meth:`BlueSkyWorld.end`) one batch may take.
MAX_LOS_RECORD = 2e9
#: BlueSky's mean Earth radius (``bluesky.tools.aero.Rearth``), m.
EARTH_RADIUS_M = 6_371_000.0
NM_M = 1852.0
FT_M = 0.3048

G_MPS2 = 9.80665   # BlueSky's g0

#: Episodes of one batch fly at least this far apart (east-west) in one BlueSky simulation.
EPISODE_SPACING_M = 100_000.0
#: How fast any BlueSky type may fly, for the spacing (OpenAP's fastest airliners at low altitude stay below).
_REACH_SPEED_MPS = 250.0
#: The steepest bank the derived default takes (load factor 1.41).
MAX_DERIVED_BANK_DEG = 45.0

INSTALL_HINT = "BlueSky is not installed: pip install 'corridorsb3[bluesky]' (bluesky-simulator)"

#: The BlueSky type flown for each aircraft preset, and why (docs/bluesky.md has the measured envelopes).
#: Both presets fly 31-90 m/s (60-175 kt). BlueSky's fixed-wing types (OpenAP's airliners and C550, its own
#: AT45, DH8D, ...) cannot fly below 64-72 m/s, so they would cut off the lower half of the envelope that the
#: policies use to hold a slot; the EC35 (EC135, OpenAP's rotorcraft file) flies 0-72 m/s with 3.5 m/s^2 of
#: acceleration, the closest envelope: it loses only 72-90 m/s. Its turns are bank-limited like any type's.
ACTYPE_BY_PRESET: dict[str, str] = {"paper": "EC35", "authors-code": "EC35", "custom": "EC35"}


class BlueSkyMissing(RuntimeError):
    """The ``[bluesky]`` extra is not installed (the message says how to install it)."""


@dataclass(frozen=True)
class BlueSkyConfig:
    """How the package's episodes are flown in BlueSky.

    :param actype: BlueSky aircraft type; ``None``: :data:`ACTYPE_BY_PRESET` for the flown preset.
    :param bank_deg: the autopilot's bank limit: turn rate ``g tan(bank) / v``. ``None``: the bank at which the
        type turns at the preset's ``omega_max_radps`` at the fastest speed it flies (the preset's ``v_max`` or the
        type's ceiling, whichever is lower), at most :data:`MAX_DERIVED_BANK_DEG`; so the flown turn rate is the
        preset's at every speed (``paper`` on the EC35: 28.8 deg). BlueSky's own default is 25 deg.
    :param altitude_m: every aircraft flies level at this altitude (1,000 ft).
    :param ref_lat_deg: latitude of the layout's origin.
    :param ref_lon_deg: longitude of the layout's origin.
    :param resolution: ``"off"``, or ``"mvp"`` for BlueSky's own conflict resolution (``RESO MVP``).
    :param workdir: BlueSky's folder (settings, navigation cache, output); ``None``: a temporary one.
    :param substeps: BlueSky steps per env step (its ``DT`` is the env's step over this), the targets held.
        BlueSky moves each step along the heading and speed it reached at the end of it (Euler), so a turn's
        path is offset by up to one step of travel (``v dt``) from the exact arc; substeps shrink that.
    """

    actype: str | None = None
    bank_deg: float | None = None
    altitude_m: float = 1000.0 * FT_M
    ref_lat_deg: float = 0.0
    ref_lon_deg: float = 0.0
    resolution: str = "off"
    workdir: str | None = None
    substeps: int = 1

    def validate(self) -> None:
        if not isinstance(self.substeps, int) or not 1 <= self.substeps <= 100:
            raise ValueError(f"substeps must be an integer in [1, 100], got {self.substeps!r}")
        if self.bank_deg is not None and not 0.0 < self.bank_deg < 90.0:
            raise ValueError(f"bank_deg must be in (0, 90), got {self.bank_deg!r}")
        if not -80.0 <= self.ref_lat_deg <= 80.0:
            raise ValueError(f"ref_lat_deg must be in [-80, 80] (the flat-Earth formulas fail near the poles), "
                             f"got {self.ref_lat_deg!r}")
        if not -180.0 <= self.ref_lon_deg <= 180.0:
            raise ValueError(f"ref_lon_deg must be in [-180, 180], got {self.ref_lon_deg!r}")
        if not 0.0 < self.altitude_m <= 3000.0:
            raise ValueError(f"altitude_m must be in (0, 3000], got {self.altitude_m!r}")
        if self.resolution not in ("off", "mvp"):
            raise ValueError(f"resolution must be 'off' or 'mvp', got {self.resolution!r}")


@dataclass(frozen=True)
class TangentPlane:
    """The layout's metres (x east, y north) on the Earth, about a reference point (equirectangular)."""

    lat0_deg: float
    lon0_deg: float

    def to_latlon(self, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(N, 2)`` m -> latitudes, longitudes ``(N,)`` in degrees."""
        lat = self.lat0_deg + np.degrees(pos[:, 1] / EARTH_RADIUS_M)
        lon = self.lon0_deg + np.degrees(pos[:, 0] / (EARTH_RADIUS_M * np.cos(np.radians(self.lat0_deg))))
        return lat, lon

    def to_xy(self, lat: np.ndarray, lon: np.ndarray) -> np.ndarray:
        """Latitudes, longitudes ``(N,)`` in degrees (longitudes folded into [-180, 180) or not) -> ``(N, 2)`` m."""
        dlon = np.mod(np.asarray(lon) - self.lon0_deg + 180.0, 360.0) - 180.0
        x = np.radians(dlon) * EARTH_RADIUS_M * np.cos(np.radians(self.lat0_deg))
        y = np.radians(np.asarray(lat) - self.lat0_deg) * EARTH_RADIUS_M
        return np.stack([x, y], axis=1)


def compass_deg(heading_rad: np.ndarray) -> np.ndarray:
    """The package's heading (rad, anticlockwise from east) as BlueSky's (deg, clockwise from north)."""
    return np.mod(90.0 - np.degrees(heading_rad), 360.0)


def heading_rad(compass: np.ndarray) -> np.ndarray:
    """BlueSky's heading (deg, clockwise from north) as the package's (rad, anticlockwise from east)."""
    return wrap_angle(np.radians(90.0 - np.asarray(compass, dtype=float)))


class _QuietScreen:
    """BlueSky's screen object without a screen (as BlueSky-Gym runs it): messages are kept, not printed."""

    def __init__(self) -> None:
        self.messages: list[str] = []

    def echo(self, text: str = "", flags: int = 0) -> None:
        self.messages.append(str(text))

    def update(self) -> None:
        pass

    def reset(self) -> None:
        pass

    def __getattr__(self, name: str) -> Any:   # every other screen call (route display, ...) does nothing
        return lambda *args, **kwargs: None


_started: dict[str, Any] = {}


def start(workdir: str | None = None) -> Any:
    """The process's BlueSky (the ``bluesky`` module), initialised on first use in ``workdir`` (created if needed)
    or a temporary folder.

    :raises BlueSkyMissing: without the ``[bluesky]`` extra.
    :raises ValueError: BlueSky already runs in this process in another folder than ``workdir``.
    """
    if _started:
        if workdir is not None and str(Path(workdir).resolve()) != _started["workdir"]:
            raise ValueError(f"BlueSky already runs in {_started['workdir']} in this process; it cannot move to "
                             f"{workdir}")
        return _started["bs"]
    try:
        import bluesky as bs
    except ImportError:
        raise BlueSkyMissing(INSTALL_HINT) from None
    if workdir is None:
        folder = tempfile.mkdtemp(prefix="corridorsb3-bluesky-")
        atexit.register(shutil.rmtree, folder, True)
    else:
        folder = str(Path(workdir).resolve())
        Path(folder).mkdir(parents=True, exist_ok=True)
    out = io.StringIO()
    # BlueSky reports its start-up (config, navigation data, missing optional modules) on stdout.
    with contextlib.redirect_stdout(out):
        bs.init(mode="sim", detached=True, workdir=folder)
    bs.scr = _QuietScreen()
    _started.update(bs=bs, workdir=folder, log=out.getvalue())
    return bs


def bluesky_version() -> str | None:
    """The installed ``bluesky-simulator``'s version, or ``None``."""
    from importlib import metadata

    try:
        return metadata.version("bluesky-simulator")
    except metadata.PackageNotFoundError:
        return None


def known_types(bs: Any) -> set[str] | None:
    """The types BlueSky's OpenAP performance model flies as themselves (``None`` for another model)."""
    coeff = getattr(bs.traf.perf, "coeff", None)
    if coeff is None or not hasattr(coeff, "actypes_rotor"):
        return None
    return {t.upper() for t in coeff.actypes_rotor} | {t.upper() for t in coeff.actypes_fixwing}


def _state_based_detect(bs: Any, traf: Any) -> tuple:
    """BlueSky's state-based conflict detection (``StateBased``, what ``ASAS ON`` selects) on ``traf`` now: its
    confpairs, lospairs, ... The method uses none of its object's state. (BlueSky 1.1.1's compiled
    ``cstatebased.detect`` finds no pairs when called so: not used.)"""
    from bluesky.traffic.asas.statebased import StateBased

    cd = bs.traf.cd
    return StateBased.detect(None, traf, traf, cd.rpz, cd.hpz, cd.dtlookahead)


def _command(bs: Any, line: str) -> None:
    """Run one stack command now; a refused one raises with BlueSky's own words."""
    screen = bs.scr
    before = len(screen.messages)
    bs.stack.stack(line)
    bs.stack.process()
    said = " ".join(screen.messages[before:])
    if "error" in said.lower() or "unknown" in said.lower() or "doesn't exist" in said.lower():
        raise ValueError(f"BlueSky refused {line!r}: {said}")


class BlueSkyWorld(World):
    """A :class:`~corridorsb3.analysis.evaluation.World` that flies a batch's episodes in BlueSky.

    :param config: :class:`BlueSkyConfig`.
    :param preset: the flown aircraft preset, for the default type.
    """

    def __init__(self, config: BlueSkyConfig, preset: str = "paper") -> None:
        config.validate()
        self.config = config
        self.actype = (config.actype or ACTYPE_BY_PRESET.get(preset, "EC35")).upper()
        self.plane = TangentPlane(config.ref_lat_deg, config.ref_lon_deg)
        self.bs = start(config.workdir)
        from bluesky.tools.aero import vtas2cas

        self._vtas2cas = vtas2cas
        known = known_types(self.bs)
        if known is not None and self.actype not in known:
            # OpenAP would silently fly a B744 in its place.
            raise ValueError(f"unknown BlueSky type {self.actype!r} for its performance model; known: "
                             f"{', '.join(sorted(known))}")
        #: The bank limit flown in the last batch, deg (``config.bank_deg`` or the derived one).
        self.bank_deg: float | None = config.bank_deg
        #: The type's speed ceiling in the last batch, m/s (BlueSky's performance model).
        self.type_vmax_mps: float | None = None
        self.spacing_m = EPISODE_SPACING_M
        self.aircraft_steps = 0
        self._ids: list[str] = []
        self._row_of: dict[str, int] = {}
        self._flying = np.zeros(0, dtype=int)
        self._offset = np.zeros((0, 2))
        self._los: list[np.ndarray] = []
        self._resolved: list[np.ndarray] = []
        self._episodes = self._n = 0

    def describe(self) -> dict[str, Any]:
        """The simulator, its version and how it flew the last batch (type, bank, resolution, ...)."""
        cfg = self.config
        return {"simulator": "bluesky", "bluesky_version": bluesky_version(), "actype": self.actype,
                "bank_deg": self.bank_deg, "type_vmax_mps": self.type_vmax_mps, "substeps": cfg.substeps,
                "resolution": cfg.resolution, "altitude_m": cfg.altitude_m, "ref_lat_deg": cfg.ref_lat_deg,
                "ref_lon_deg": cfg.ref_lon_deg, "episode_spacing_m": self.spacing_m}

    # --- the batch -----------------------------------------------------------------------------------------
    def begin(self, fleet: Fleet, rows: int) -> None:
        bs, cfg, ac = self.bs, self.config, fleet.config.aircraft
        if getattr(fleet.scenario, "layouts", None):  # at the first batch, before anything is flown
            raise ValueError("the BlueSky bridge flies episodes of one length; this scenario mixes layouts of other "
                             "lengths (scenario_params layouts): fly it without them")
        if not fleet.type_table.one_type:
            raise ValueError("the BlueSky bridge flies one aircraft type's limits (`aircraft`); this fleet flies "
                             "others (aircraft_mix or an inflow's aircraft): fly one type with --aircraft")
        if ac.v_min_mps < 2.0:
            raise ValueError(f"BlueSky reads speeds under 2 m/s as Mach numbers; v_min_mps {ac.v_min_mps} cannot "
                             "be commanded")
        bs.traf.reset()
        mvp = MVP()
        # Detection inside BlueSky's step is only needed to resolve; the LoS count runs the detector itself, once
        # per sample, so without resolution the step skips it.
        for line in (f"DT {fleet.config.dt_s / cfg.substeps:.12g}",
                     "ASAS ON" if cfg.resolution == "mvp" else "ASAS OFF",
                     "RESO MVP" if cfg.resolution == "mvp" else "RESO OFF"):
            _command(bs, line)
        bs.traf.cd.setrpz(fleet.config.separation_m / NM_M)   # ZONER, in full precision
        if cfg.resolution == "mvp":
            # The package's mvp layer predicts as far ahead and protects the same radius.
            for line in (f"DTLOOK {mvp.lookahead_s:g}", f"RFACH {mvp.margin:g}", "RMETHH BOTH", "RMETHV OFF"):
                _command(bs, line)
        n = fleet.n_agents
        self._n, self._episodes = n, rows // n
        record = self._episodes * (int(fleet.episode_steps[:self._episodes].max()) + 1) * n * n
        if record > MAX_LOS_RECORD:
            # BlueSky's own loss-of-separation pairs are kept as (episodes, samples, N, N) booleans.
            raise ValueError(f"BlueSky's loss-of-separation record of {self._episodes} episodes of {n} aircraft would "
                             f"take {record / 1e9:.1f} GB (at most {MAX_LOS_RECORD / 1e9:g}); fly fewer aircraft, "
                             "shorter episodes or fewer episodes at once (batch_envs)")
        self._ids = [f"E{b:03d}A{i:03d}" for b in range(self._episodes) for i in range(n)]
        self._row_of = {acid: k for k, acid in enumerate(self._ids)}
        # The episodes fly side by side, spacing_m apart along x (the plane is the same at every offset along
        # it): beyond the layout's width, what an aircraft can fly in an episode and the resolution's look-ahead,
        # so that no episode's aircraft meets, senses or resolves against another's.
        cors = fleet.episode_corridors[:self._episodes].reshape(-1, 5)
        cors = cors[np.isfinite(cors[:, 0])]
        xs = np.concatenate([fleet.pos[:rows, 0], cors[:, 0], cors[:, 0] + cors[:, 3] * np.cos(cors[:, 2]),
                             fleet.episode_goals[:self._episodes, :, 0].reshape(-1)])
        xs = xs[np.abs(xs) < PADDED_GOAL_M]
        reach = _REACH_SPEED_MPS * (fleet.config.episode_s + 2.0 * mvp.lookahead_s)
        self.spacing_m = max(EPISODE_SPACING_M, float(xs.max() - xs.min()) + 2.0 * reach)
        span_deg = np.degrees(self._episodes * self.spacing_m
                              / (EARTH_RADIUS_M * np.cos(np.radians(cfg.ref_lat_deg))))
        if span_deg > 180.0:
            raise ValueError(f"{self._episodes} episodes {self.spacing_m / 1000:.0f} km apart span {span_deg:.0f} deg "
                             f"of longitude at latitude {cfg.ref_lat_deg:g}; fly fewer at once (batch_envs)")
        self._offset = np.stack([np.repeat(np.arange(self._episodes) * self.spacing_m, n), np.zeros(rows)], 1)
        self._flying = np.zeros(0, dtype=int)
        self.type_vmax_mps = None
        # A fixed fleet flies every slot from the start; a stream's slots start empty, and take aircraft as they
        # appear (step).
        self._create(fleet, np.flatnonzero(fleet.active[:rows]))
        if not bs.traf.ntraf:
            bs.sim.op()   # BlueSky starts stepping only once it has traffic; a stream's first aircraft come later
        self._los = [self._loss_of_separation()]
        self._resolved = [np.zeros(rows, dtype=bool)]

    def _create(self, fleet: Fleet, new: np.ndarray) -> None:
        """Create the aircraft of rows ``new`` in BlueSky, after those flying; the first creation of a batch sets
        the type's speed ceiling and the bank limit."""
        if not new.size:
            return
        bs, cfg, ac = self.bs, self.config, fleet.config.aircraft
        ids = [self._ids[r] for r in new]
        lat, lon = self.plane.to_latlon(fleet.pos[new] + self._offset[new])
        alt = np.full(new.size, cfg.altitude_m)
        bs.traf.cre(ids, actype=self.actype, aclat=lat, aclon=lon, achdg=compass_deg(fleet.heading[new]), acalt=alt,
                    acspd=self._vtas2cas(fleet.speed[new], alt))
        if list(bs.traf.id)[-new.size:] != ids or bs.traf.type[-1] != self.actype:
            raise ValueError(f"BlueSky did not create the {new.size} {self.actype} aircraft asked for")
        if self.type_vmax_mps is None:
            self.type_vmax_mps = float(np.min(bs.traf.perf.vmax))
            if cfg.bank_deg is None:
                top = min(ac.v_max_mps, self.type_vmax_mps)
                self.bank_deg = min(MAX_DERIVED_BANK_DEG,
                                    float(np.degrees(np.arctan(ac.omega_max_radps * top / G_MPS2))))
        bs.traf.ap.bankdef[-new.size:] = np.radians(self.bank_deg)
        self._flying = np.concatenate([self._flying, new])

    def step(self, fleet: Fleet, u: np.ndarray, envs: np.ndarray) -> StepResult:
        bs, rows = self.bs, self._flying
        # BlueSky keeps its aircraft in creation order and a deletion closes the gap, so its k-th aircraft is
        # the k-th of ours still flying.
        if list(bs.traf.id) != [self._ids[r] for r in rows]:
            raise RuntimeError("BlueSky's aircraft are not the ones this world created (another caller?)")
        ac, dt = fleet.config.aircraft, fleet.config.dt_s
        omega, accel = scale_action(u[rows], ac)
        idx = np.arange(rows.size)
        # One step ahead: the autopilot turns at its bank-limited rate and accelerates at the type's limit.
        bs.traf.ap.selhdgcmd(idx, np.mod(bs.traf.hdg - np.degrees(omega * dt), 360.0))
        tas = np.clip(fleet.speed[rows] + accel * dt, ac.v_min_mps, ac.v_max_mps)
        bs.traf.ap.selspdcmd(idx, self._vtas2cas(tas, bs.traf.alt))
        for _ in range(self.config.substeps):
            bs.sim.step()
        if abs(bs.sim.simdt * self.config.substeps - dt) > 1e-9:
            raise RuntimeError(f"BlueSky stepped {bs.sim.simdt} s, not the env's {dt} s over {self.config.substeps}")
        pos, hdg, spd = fleet.pos.copy(), fleet.heading.copy(), fleet.speed.copy()
        pos[rows] = self.plane.to_xy(bs.traf.lat, bs.traf.lon) - self._offset[rows]
        hdg[rows] = heading_rad(bs.traf.hdg)
        spd[rows] = bs.traf.tas
        result = fleet.step_to(pos, hdg, spd, envs)
        resolved = np.zeros(self._n * self._episodes, dtype=bool)
        if self.config.resolution != "off":
            resolved[rows] = np.asarray(bs.traf.cr.active, dtype=bool)   # BlueSky's resolution steered it
        self._resolved.append(resolved)
        self.aircraft_steps += rows.size
        # Gone: arrived, or a stream's aircraft removed or replaced in its slot by a new one this step.
        gone = ~fleet.active[rows] | result.spawned[rows]
        if gone.any():
            bs.traf.delete(np.flatnonzero(gone))
            self._flying = rows[~gone]
        new = np.flatnonzero(result.spawned[:self._n * self._episodes])
        for r in new:   # a stream's new aircraft: a name of its own (the slot's last one may still be listed)
            b, i = divmod(int(r), self._n)
            self._ids[r] = f"E{b:03d}A{i:03d}F{int(fleet.flight[r]):05d}"
            self._row_of[self._ids[r]] = int(r)
        self._create(fleet, new)
        self._los.append(self._loss_of_separation())
        return result

    def end(self, samples: int) -> dict[str, np.ndarray]:
        los = np.zeros((self._episodes, samples, self._n, self._n), dtype=bool)
        los[:, :len(self._los)] = np.moveaxis(np.array(self._los), 0, 1)
        resolved = np.zeros((samples, self._episodes * self._n), dtype=bool)
        resolved[:len(self._resolved)] = np.array(self._resolved)
        if self.bs.traf.ntraf:
            self.bs.traf.delete(np.arange(self.bs.traf.ntraf))
        return {"simulator_los": los,
                "intervened": np.moveaxis(resolved.reshape(samples, self._episodes, self._n), 0, 1)}

    def _loss_of_separation(self) -> np.ndarray:
        """``(B, N, N)``: the pairs BlueSky's own state-based detection finds in loss of separation now."""
        bs, n = self.bs, self._n
        out = np.zeros((self._episodes, n, n), dtype=bool)
        if bs.traf.ntraf < 2:
            return out
        for a, b in _state_based_detect(bs, bs.traf)[1]:   # lospairs, each pair from both sides
            ea, ia = divmod(self._row_of[a], n)
            eb, ib = divmod(self._row_of[b], n)
            if ea != eb:
                raise RuntimeError(f"BlueSky found {a} and {b} of two episodes in loss of separation")
            out[ea, ia, ib] = True
        return out


def require_bluesky(why: str = "") -> None:
    """The ``[bluesky]`` extra is installed, checked before anything is loaded or flown.

    :raises ValueError: one line naming how to install it, after ``why``.
    """
    try:
        import bluesky  # noqa: F401
    except ImportError:
        raise ValueError(why + INSTALL_HINT) from None


def check_workdir(workdir: str | os.PathLike | None) -> None:
    """``--bluesky-dir``: a folder, or a path where one can be made.

    :raises ValueError: one line.
    """
    if workdir and os.path.exists(workdir) and not os.path.isdir(workdir):
        raise ValueError(f"--bluesky-dir {workdir} is not a folder")


def benchmark_worlds(name: str, worlds: Sequence[str], workdir: str | None) -> dict[str, Callable[[str], World]]:
    """The BlueSky worlds a benchmark spec ``name`` flies in (``bluesky``: no resolution; ``bluesky-mvp``: BlueSky's
    RESO MVP), each a factory of an aircraft preset; none where the spec flies only the engine.

    :raises ValueError: one line: a ``workdir`` for a spec that does not fly in BlueSky, or BlueSky missing.
    """
    if not {"bluesky", "bluesky-mvp"} & set(worlds):
        if workdir:
            raise ValueError(f"--bluesky-dir: benchmark {name!r} does not fly in BlueSky (worlds: {', '.join(worlds)})")
        return {}
    check_workdir(workdir)
    require_bluesky(f"benchmark {name!r} flies in BlueSky: ")
    return {world: (lambda preset, resolution=resolution: BlueSkyWorld(
                BlueSkyConfig(workdir=workdir, resolution=resolution), preset=preset))
            for world, resolution in (("bluesky", "off"), ("bluesky-mvp", "mvp"))}
