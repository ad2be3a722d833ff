# Real aircraft seen by a simulated 3-D radar: the truth is the OpenSky Network's ADS-B state
# vectors of 12 July 2021, 14:00-14:20 UTC over southern England (Stone Soup's demo file
# OpenSky_Plane_States.csv, MIT licence, ../shared/realdata/README.md), interpolated to the
# radar's scans; the radar (range, azimuth, elevation, P_D < 1, clutter) is simulated. The data
# live outside the repository, in ../shared/realdata/stonesoup_demos/ beside it (docs/surveillance.md).
#   tracker run scenarios/realdata/opensky_radar_3d.yaml --out OUT
#   tracker compare scenarios/realdata/opensky_radar_3d.yaml --strategies gnn-maha,gnn-assoll,mht,jpda --runs 4 --out OUT
name: opensky_radar_3d
description: OpenSky ADS-B aircraft around London Heathrow seen by a simulated 3-D terminal radar (4 s scans).
seed: 11
# 4 s: a terminal radar's revisit (15 rpm); the reports come every 10 s, so most scans fall
# between two reports (the truth is interpolated). 298 scans cover the file's 20 minutes from
# its first whole scan (below).
timing: {frames: 298, dt: 4.0}
# 100 km around the radar (every corner within the radar's 150 km), from the ground below the
# tangent plane at the corners (-1.6 km at 141 km) to above the highest flight level (12.8 km).
region: {x: [-100000, 100000], y: [-100000, 100000], z: [-2000, 14000]}
targets:
  from:
    file: ../../../shared/realdata/stonesoup_demos/OpenSky_Plane_States.csv
    format: opensky-csv
    # the local frame at London Heathrow's aerodrome reference point (51.4700 N, 0.4543 W,
    # 25 m): the busiest airspace of the file (15.6 aircraft per scan within 100 km, 38 in
    # 20 minutes, against 13.4 around the data's median point), climbs and descents included
    origin: {lat: 51.4700, lon: -0.4543, alt: 25}
    # the file's first line is a scan of one aircraft at 14:00:00, its first whole scan (47
    # aircraft) comes at 14:00:10: scenario time 0 is that scan
    start: 10
    altitude: geoaltitude   # the GNSS height (the radar sees geometry, not pressure levels)
    velocity: reports       # the reports' speed, heading and vertical rate
    # the file's scans are 10 s apart; 99 % of an aircraft's consecutive reports are 10 s
    # apart, the rest 20-660 s: an aircraft is not interpolated across more than 30 s
    max_gap: 30
    min_reports: 3          # an aircraft seen once or twice in 20 minutes is not a target
    clip: fov               # the targets are the aircraft inside the radar's coverage
sensors:
  - name: radar
    # on a 15 m mast at the frame's origin
    model: {range_azimuth_elevation: {position: [0, 0, 15]}}
    p_d: 0.9
    # all around, 150 km, from 1 degree below the horizontal (low aircraft far away are below
    # the origin's tangent plane) to 60 degrees
    fov: {max_range: 150000, elevation_deg: [-1, 60]}
    clutter: {rate: 20}     # false detections per scan, uniform over the coverage
    # 50 m in range, 0.15 degrees in azimuth, 0.3 degrees in elevation (a terminal primary
    # radar's accuracy; an elevation from a 3-D radar's stacked beams)
    noise: {R: [2500, 6.85e-6, 2.74e-5]}
tracker:
  # 4 runs of tracker compare (docs/surveillance.md): gnn-assoll, mht and jpda within 1 m of
  # mean GOSPA of one another, gnn-maha 7 m behind with 2-3 more ID switches per run
  strategy: gnn-assoll
  gate: 0.999
  # IMM tracks (docs/imm.md): 3-D constant velocity, and a coordinated turn in the x-y plane
  # with a vertical constant velocity, as air_3d_imm.yaml. Airliners fly straight legs, turn
  # onto the approach and in the holding stacks at 3 degrees/s (0.05 rad/s), climb and
  # descend: on this file the IMM's mean GOSPA was 1073 m against 1167 m for cv with q 5 and
  # 1181 / 1184 m for q 1 / 20 (one gnn-maha run, seed 11), with 26 ID switches against 40
  motion:
    imm:
      models:
        - {model: cv, q: 1}
        - {model: ct, q: 1, q_omega: 0.001, q_z: 1}
      sojourn: [120, 40]      # straight legs of minutes, turns of tens of seconds
      initial: [0.8, 0.2]
      fill: {omega: [0, 0.0025]}   # a straight leg's turn rate: mean 0, std 0.05 rad/s
  motions:   # --strategies gnn-maha:motion=cv for constant velocity alone
    # white-noise acceleration of 5 m^2/s^3 per axis: about 4.5 m/s^2 over a 4 s scan, an
    # airliner's turn at 25 degrees of bank (air_3d.yaml's value)
    cv: {model: cv, q: 5}
  lifecycle: {confirm: [3, 4], delete_misses: 4}
  initiation: {position_std: 1000, velocity_std: 300, turn_rate_std: 0.05}
# 1 km: well above the errors of a held track at 100 km (260 m across, 520 m in height)
metrics: {gospa: {c: 1000, p: 2}}
