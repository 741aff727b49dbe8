# imualign phantom study, preset paper, seed 1; truth in truth.yaml
# regenerate: imualign simulate <folder> --preset paper --seed 1
format: imualign-study/1
name: weygers2021-phantom
specimen: specimen.yaml
sample_rate_hz: 100
units: {gyroscope: rad/s, accelerometer: m/s^2, markers: mm}
windows: {length: 500, count: 4, offset: 0}
models: [hinge_norm, hinge_rotation, two_axes]
pipeline: {}
output: results
trials:
  - id: T01
    plane: vertical
    excitation: slow
    rom_deg: 60
    imu_femur: trials/T01/imu_femur.csv
    imu_tibia: trials/T01/imu_tibia.csv
    markers: trials/T01/markers.csv
  - id: T02
    plane: vertical
    excitation: slow
    rom_deg: 110
    imu_femur: trials/T02/imu_femur.csv
    imu_tibia: trials/T02/imu_tibia.csv
    markers: trials/T02/markers.csv
  - id: T03
    plane: vertical
    excitation: fast
    rom_deg: 60
    imu_femur: trials/T03/imu_femur.csv
    imu_tibia: trials/T03/imu_tibia.csv
    markers: trials/T03/markers.csv
  - id: T04
    plane: vertical
    excitation: fast
    rom_deg: 110
    imu_femur: trials/T04/imu_femur.csv
    imu_tibia: trials/T04/imu_tibia.csv
    markers: trials/T04/markers.csv
  - id: T05
    plane: vertical
    excitation: mixed
    rom_deg: 60
    imu_femur: trials/T05/imu_femur.csv
    imu_tibia: trials/T05/imu_tibia.csv
    markers: trials/T05/markers.csv
  - id: T06
    plane: vertical
    excitation: mixed
    rom_deg: 110
    imu_femur: trials/T06/imu_femur.csv
    imu_tibia: trials/T06/imu_tibia.csv
    markers: trials/T06/markers.csv
  - id: T07
    plane: horizontal
    excitation: slow
    rom_deg: 60
    imu_femur: trials/T07/imu_femur.csv
    imu_tibia: trials/T07/imu_tibia.csv
    markers: trials/T07/markers.csv
  - id: T08
    plane: horizontal
    excitation: slow
    rom_deg: 110
    imu_femur: trials/T08/imu_femur.csv
    imu_tibia: trials/T08/imu_tibia.csv
    markers: trials/T08/markers.csv
  - id: T09
    plane: horizontal
    excitation: fast
    rom_deg: 60
    imu_femur: trials/T09/imu_femur.csv
    imu_tibia: trials/T09/imu_tibia.csv
    markers: trials/T09/markers.csv
  - id: T10
    plane: horizontal
    excitation: fast
    rom_deg: 110
    imu_femur: trials/T10/imu_femur.csv
    imu_tibia: trials/T10/imu_tibia.csv
    markers: trials/T10/markers.csv
  - id: T11
    plane: horizontal
    excitation: mixed
    rom_deg: 60
    imu_femur: trials/T11/imu_femur.csv
    imu_tibia: trials/T11/imu_tibia.csv
    markers: trials/T11/markers.csv
  - id: T12
    plane: horizontal
    excitation: mixed
    rom_deg: 110
    imu_femur: trials/T12/imu_femur.csv
    imu_tibia: trials/T12/imu_tibia.csv
    markers: trials/T12/markers.csv
  - id: T13
    plane: mixed
    excitation: slow
    rom_deg: 60
    imu_femur: trials/T13/imu_femur.csv
    imu_tibia: trials/T13/imu_tibia.csv
    markers: trials/T13/markers.csv
  - id: T14
    plane: mixed
    excitation: slow
    rom_deg: 110
    imu_femur: trials/T14/imu_femur.csv
    imu_tibia: trials/T14/imu_tibia.csv
    markers: trials/T14/markers.csv
  - id: T15
    plane: mixed
    excitation: fast
    rom_deg: 60
    imu_femur: trials/T15/imu_femur.csv
    imu_tibia: trials/T15/imu_tibia.csv
    markers: trials/T15/markers.csv
  - id: T16
    plane: mixed
    excitation: fast
    rom_deg: 110
    imu_femur: trials/T16/imu_femur.csv
    imu_tibia: trials/T16/imu_tibia.csv
    markers: trials/T16/markers.csv
  - id: T17
    plane: mixed
    excitation: mixed
    rom_deg: 60
    imu_femur: trials/T17/imu_femur.csv
    imu_tibia: trials/T17/imu_tibia.csv
    markers: trials/T17/markers.csv
  - id: T18
    plane: mixed
    excitation: mixed
    rom_deg: 110
    imu_femur: trials/T18/imu_femur.csv
    imu_tibia: trials/T18/imu_tibia.csv
    markers: trials/T18/markers.csv
