"""A city bus over a round-top hump and a pothole, linear vs two-stage damper (issue 14's table).

Two buses, each event alone on a flat road (``[road] random = false``), at 10, 20, 30 and
40 km/h, with the unilateral tyre on (``[vehicle] lift_off = true``: the tyre cannot pull
the road; the wheel flies until it lands):

* the seed bus (the 3-DOF quarter bus of Table 1) and its two dampers (linear c_s0 = 10000
  N*s/m; two-stage eq. (3)-(6), beta = 70/30), through the study pipeline (``run_study``):
  point contact, and for the pothole also the enveloping tyre (``contact = "tandem-cam"``,
  ``ridelab.contact``);
* the pitch-plane bus preset (``ridelab.models.bus_preset("pitch-plane")``: GMC PD-4107
  body, axles and seats ASSUMED, ``ridelab.models.BUS_SOURCE``), dampers per axle at the
  seed's damping ratio on each axle's share of the body (as benchmarks/models_table.py),
  run through ``ridelab.multi_engine`` / ``ridelab.multibody`` (the rear axle meets each
  event a wheelbase later), point contact.

Events:

* round-top hump: 3.7 m long, 75 mm high (the UK round-top hump, Watts, TRRL LR 597; 75 mm:
  DfT Traffic Advisory Leaflet 2/96, the height used on bus routes);
* pothole: 0.6 m long, 50 mm deep, flat-bottomed with 60 mm edges (events.py: L / 10).

Columns: driver Wk-weighted VDV (whole crossing, ISO 2631-1 eq. (8)), crest factor and MTVV
(seed bus), peak driver acceleration (unweighted), peak suspension travel (compression and
rebound; per axle for the pitch plane), minimum tyre load (kN; the static load of the seed
bus is 23.05 kN) and the time the tyre is off the road.

Usage: python benchmarks/events_table.py   (raw output: benchmarks/events_table_output.txt)
"""

import math

import numpy as np

from _common import ridelab  # noqa: F401  (the source tree on the path)
from ridelab import damper, events, multibody
from ridelab.cases import Case
from ridelab.models import bus_preset
from ridelab.multibody import Nonlinear
from ridelab.study import parse_study
from ridelab.vehicle import BUS_TABLE1

EVENTS = {
    "round-top hump 3.7 m x 75 mm": {"type": "round-top", "at_m": 10.0, "length_m": 3.7,
                                      "height_m": 0.075},
    "pothole 0.6 m x 50 mm": {"type": "pothole", "at_m": 10.0, "length_m": 0.6,
                              "height_m": -0.05},
}
SPEEDS_KMH = [10.0, 20.0, 30.0, 40.0]
ZETA = 10000.0 / (2 * math.sqrt(1e5 * 2000.0))      # the seed's Table 1 with c_s0 = 1e4
TWO_STAGE = dict(beta=70 / 30, alpha_c=-0.2, alpha_r=0.1, gamma_c=0.5, gamma_r=0.25)


def study_of(event: dict, contact: str = "point"):
    """The seed study's vehicle and dampers over one event on a flat road, unilateral tyre."""
    seed = ridelab.load_study().source
    data = {"name": "events", "vehicle": {**seed["vehicle"], "contact": contact,
                                          "lift_off": True},
            "damper": seed["damper"], "road": {"random": False, "event": [event]},
            "speeds": {"list_kmh": SPEEDS_KMH}}
    return parse_study(data, None)


def seed_table(title: str, event: dict, contact: str = "point") -> None:
    cols = [("vdv_m_s1_75", "VDV m/s^1.75", 1.0, "{:.3f}"), ("crest_factor", "CF", 1.0, "{:.1f}"),
            ("mtvv_m_s2", "MTVV m/s2", 1.0, "{:.3f}"),
            ("seat_peak_m_s2", "seat peak m/s2", 1.0, "{:.2f}"),
            ("travel_bump_m", "bump travel mm", 1e3, "{:.1f}"),
            ("travel_rebound_m", "rebound travel mm", 1e3, "{:.1f}"),
            ("tyre_load_min_n", "min tyre load kN", 1e-3, "{:.2f}"),
            ("tyre_off_s", "off road s", 1.0, "{:.3f}")]
    t = ridelab.run_study(study_of(event, contact)).table()
    print(f"\nseed bus (3-DOF, Table 1), {title}, contact = {contact}, lift_off = true\n")
    print("| km/h | damper | " + " | ".join(c[1] for c in cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    rows = sorted(range(len(t["damper"])), key=lambda i: (t["speed_kmh"][i], t["damper"][i]))
    for i in rows:
        cells = [f.format(t[k][i] * s) for k, _, s, f in cols]
        print(f"| {t['speed_kmh'][i]:g} | {t['damper'][i]} | " + " | ".join(cells) + " |")


def pitch_dampers():
    """Per-axle laws of the pitch-plane bus: (name, front, rear), the seed's zeta per axle."""
    bus = bus_preset("pitch-plane")
    L = bus.wheelbase
    c_f = ZETA * 2 * math.sqrt(bus.front.k_s * bus.m_s * bus.b_m / L)
    c_r = ZETA * 2 * math.sqrt(bus.rear.k_s * bus.m_s * bus.a_m / L)
    return bus, [("linear", damper.linear(c_f, "linear"), damper.linear(c_r, "linear")),
                 ("two-stage", damper.two_stage(c_f, name="two-stage", **TWO_STAGE),
                  damper.two_stage(c_r, name="two-stage", **TWO_STAGE))]


def pitch_table(title: str, event: dict) -> None:
    from ridelab import multi_engine

    bus, laws = pitch_dampers()
    ev = events.Event(event["type"], event["at_m"], event["length_m"], event["height_m"])
    # run until the rear axle has crossed too and the slowest mode has decayed (events.py:
    # DECAY_TIMES decay times of the linearised model, each axle by its c_s0)
    model = bus.build(laws[0][1], laws[0][2])
    fn, zeta = model.damped_modes(np.array([st.damper.c_equivalent for st in model.stations]))
    settle = events.DECAY_TIMES / float(np.min(2 * np.pi * fn * zeta))
    settle += bus.wheelbase / (min(SPEEDS_KMH) / 3.6)
    road = events.EventRoad((ev,), settle)
    print(f"\npitch-plane bus (bus_preset('pitch-plane')), {title}, point contact, "
          "lift_off = true\n")
    print("| km/h | damper | VDV m/s^1.75 | seat peak m/s2 | travel front mm (bump/rebound) | "
          "travel rear mm (bump/rebound) | min tyre load front/rear kN | off road front/rear s |")
    print("|---|---|---|---|---|---|---|---|")
    for kmh in SPEEDS_KMH:
        cases = [Case(BUS_TABLE1, f, road, kmh / 3.6, 1, model=bus, rear_damper=r,
                      nonlinear=Nonlinear(unilateral=True)) for _, f, r in laws]
        _, _, grids, out = multi_engine.run_batch(cases)
        mm = multibody.metrics(out, grids[0].h)
        for l, (name, _, _) in enumerate(laws):
            tr = [f"{mm['sddmax'][l, i] * 1e3:.1f}/{-mm['sddmin'][l, i] * 1e3:.1f}"
                  for i in range(2)]
            print(f"| {kmh:g} | {name} | {mm['vdv'][l, 0]:.3f} | {mm['admax'][l, 0]:.2f} | "
                  f"{tr[0]} | {tr[1]} | {mm['tyre_min_n'][l, 0] * 1e-3:.2f}/"
                  f"{mm['tyre_min_n'][l, 1] * 1e-3:.2f} | {mm['off_s'][l, 0]:.3f}/"
                  f"{mm['off_s'][l, 1]:.3f} |")


def main():
    for title, ev in EVENTS.items():
        seed_table(title, ev)
    seed_table("pothole 0.6 m x 50 mm", EVENTS["pothole 0.6 m x 50 mm"], "tandem-cam")
    for title, ev in EVENTS.items():
        pitch_table(title, ev)


if __name__ == "__main__":
    main()
