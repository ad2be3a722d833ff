# Real ships seen by a simulated coastal radar: the truth is the AIS reports of ships in the
# Solent and Portsmouth Harbour on 12 January 2016 from 13:02 UTC (Stone Soup's demo file
# SolentAIS_20160112_130211.csv, MIT licence, ../shared/realdata/README.md), interpolated to the
# radar's scans; the radar (range, bearing, P_D < 1, sea clutter, a field of view that leaves
# out the land) is simulated. The data live outside the repository, in
# ../shared/realdata/stonesoup_demos/ beside it (docs/surveillance.md).
#   tracker run scenarios/realdata/ais_coastal_radar.yaml --out OUT
#   tracker compare scenarios/realdata/ais_coastal_radar.yaml --strategies gnn-maha,gnn-assoll,mht,jpda --runs 4 --out OUT
name: ais_coastal_radar
description: Solent AIS ships seen by a simulated coastal radar at Southsea Castle (3 s scans, 30 minutes).
seed: 5
# 3 s: a vessel-traffic radar's revisit (20 rpm); 601 scans are 30 minutes of the file's 84.5
# (ships report every 2-10 s under way, every 3 minutes at anchor)
timing: {frames: 601, dt: 3.0}
# 20 km around the radar: the radar's coverage (18 km, below) fits inside
region: {x: [-20000, 20000], y: [-20000, 20000]}
targets:
  from:
    file: ../../../shared/realdata/stonesoup_demos/SolentAIS_20160112_130211.csv
    format: ais-csv
    # the local frame at Southsea Castle (50.7778 N, 1.0889 W), on the shore of Portsea
    # Island between Spithead and the entrance of Portsmouth Harbour: 99.3 % of the file's
    # reports (89 of its 91 ships) are within 25 km of it
    origin: {lat: 50.7778, lon: -1.0889, alt: 0}
    # a ship at anchor reports every 3 minutes, so in the file's first 3 minutes ships appear
    # as their first reports come (half of them in the first 64 s): scenario time 0 is 3
    # minutes in, when every ship present from the start has reported (71 of the 91; the
    # others come later)
    start: 180
    duration: 1800
    velocity: reports       # the reports' speed and course over ground (SOG, COG)
    # a ship at anchor reports every 3 minutes (ITU-R M.1371): the 95th and 99th percentiles
    # of the file's intervals between two reports of a ship are 179 s and 182 s; a ship is not
    # interpolated across more than 200 s (42 of its 18,529 intervals are longer)
    max_gap: 200
    min_reports: 3
    # the targets are the ships inside the radar's field of view (in the region and in the
    # sector over the sea), not those behind the land or beyond its range
    clip: fov
sensors:
  - name: radar
    # at the castle, the frame's origin (a 2-D radar: the ships are on the x-y plane)
    model: {range_bearing: {position: [0, 0]}}
    p_d: 0.85               # small craft and sea clutter: a coastal radar misses some scans
    # 18 km (about 10 nautical miles) over the sea: counter-clockwise from north (90 degrees:
    # Portsmouth Harbour, the Gosport shore, Spithead, the Isle of Wight to the south) round
    # to south-east (320 degrees: Eastney); the land of Portsea Island, bearings -40 to 90
    # degrees, is outside (52 of the file's 18,620 reports are there within 18 km)
    fov: {max_range: 18000, bearing_deg: [90, 320]}
    clutter: {rate: 30}     # sea clutter: false detections per scan, uniform in range x bearing
    # 10 m in range, 0.3 degrees in bearing (an X-band vessel-traffic radar's accuracy; 52 m
    # across at 10 km)
    noise: {R: [100, 2.74e-5]}
tracker:
  # 2 runs of tracker compare (docs/surveillance.md): mean GOSPA 119 m for mht, 121 m for
  # gnn-assoll, 124 m for gnn-maha, 129 m for jpda; gnn-assoll at 2.4 times less CPU than mht
  strategy: gnn-assoll
  gate: 0.999
  # IMM tracks of two constant-velocity models (docs/imm.md): a ship moored or at anchor
  # (0.001 m^2/s^3: 0.05 m/s of drift per 3 s scan) and a ship under way changing speed and
  # course (0.1 m^2/s^3: 0.5 m/s per scan, a harbour ferry's turn); most of the ships are
  # moored. One gnn-maha run (seed 5): mean GOSPA 121 m and 222 ID switches, against
  # 131 / 138 / 139 / 151 m and 363 / 266 / 610 / 871 ID switches for a single cv with
  # q 0.01 / 0.002 / 0.05 / 0.2
  motion:
    imm:
      models:
        - {model: cv, q: 0.001}
        - {model: cv, q: 0.1}
      sojourn: [300, 60]      # moored for minutes, manoeuvring for about a minute
      initial: [0.5, 0.5]
  motions:   # --strategies gnn-maha:motion=cv for constant velocity alone
    cv: {model: cv, q: 0.01}
  lifecycle: {confirm: [3, 4], delete_misses: 5}
  initiation: {position_std: 100, velocity_std: 10}
# 200 m: above a held track's error at 18 km (94 m across). A third of the ships are moored
# within 50 m of another (alongside in the harbour, 2-3 km from the radar, where the bearing
# error is 15 m across): the tracks of such neighbours exchange, which shows as ID switches
metrics: {gospa: {c: 200, p: 2}}
