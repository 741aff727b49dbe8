# Ground truth of an imualign phantom study (docs/phantom.md). SI units; angles in degrees where named _deg;
# quaternions [w, x, y, z], Hamilton, active, target_from_source. Not read by `imualign run`.
format: imualign-phantom-truth/1
preset: paper
seed: 1
side: left
ct_flexion_deg: 7.27133496
joint_gap_m: 0.0252194607
femur:
  length_m: 0.433735112
  flexion_axis_in_anat: [0.998895786, 0.0175978953, -0.0435605625]   # against the landmarks as written in specimen.yaml
  flexion_axis_in_anat_noise_free: [0.998706524, 0.0261520507, -0.0436044685]
  flexion_axis_in_sensor: [0.640750853, -0.0842663262, 0.763110432]
  plane_errors: {transverse_deg: 1.00929531, frontal_deg: -2.4970133}   # of a perfect estimate, written landmarks
  plane_errors_noise_free: {transverse_deg: 1.5, frontal_deg: -2.5}
  ct_from_sensor: [0.224298489, 0.366522099, -0.7741033, 0.464882587]   # [w, x, y, z]
  sensor_position_in_ct_m: [0.230573835, 0.0736901665, -0.0244525428]
  anat_from_sensor: [0.881621657, -0.168149667, 0.440575961, -0.0190201759]   # written landmarks
  anat_from_sensor_noise_free: [0.881753736, -0.169644481, 0.43989106, -0.015064984]
  anat_from_ct: {rotation: [0.213777617, 0.550942048, -0.710088218, 0.38280114], translation_m: [0.116907981, 0.169085189, 0.0746267333]}
  anat_from_ct_noise_free: {rotation: [0.211926991, 0.554069071, -0.707892262, 0.383383569], translation_m: [0.11512139, 0.170423503, 0.0753130873]}
  landmarks_noise_free_m: {FHC: [0.399906221, -0.0170481053, -0.102702622], FMCC: [0.0790231674, 0.0930339848, 0.166967243], FLCC: [0.0919732005, 0.140002178, 0.162169585]}
  cluster_noise_free_m: {F1: [0.213105257, 0.123548801, -0.104334667], F2: [0.224335351, 0.0900803236, -0.0422923413], F3: [0.175636136, 0.0913032461, -0.0754622316]}
tibia:
  length_m: 0.382541701
  rotation_axis_in_anat: [0.028079042, 0.0376620344, 0.99889596]   # against the landmarks as written in specimen.yaml
  rotation_axis_in_anat_noise_free: [0.0261610129, 0.0348875521, 0.999048778]
  rotation_axis_in_sensor: [0.875171213, 0.442210583, 0.196278242]
  plane_errors: {sagittal_deg: 2.15923785, frontal_deg: 1.61016474}   # of a perfect estimate, written landmarks
  plane_errors_noise_free: {sagittal_deg: 2, frontal_deg: 1.5}
  ct_from_sensor: [0.600357095, 0.502533788, 0.397902892, -0.47823053]   # [w, x, y, z]
  sensor_position_in_ct_m: [-0.0506835811, 0.138978771, 0.251805612]
  anat_from_sensor: [0.289160568, 0.635486404, 0.0806721376, 0.711361513]   # written landmarks
  anat_from_sensor_noise_free: [0.289430432, 0.635272547, 0.0784850717, 0.711687368]
  anat_from_ct: {rotation: [0.184857872, 0.557838498, -0.728017932, 0.35303494], translation_m: [0.116666105, 0.162361858, 0.117364298]}
  anat_from_ct_noise_free: {rotation: [0.183886342, 0.556658228, -0.729499812, 0.352345646], translation_m: [0.116716524, 0.161625181, 0.11735916]}
  landmarks_noise_free_m: {TMCC: [0.0631909107, 0.105501828, 0.184218038], TLCC: [0.0753868897, 0.14428405, 0.179756801], TAC: [-0.18340373, 0.24323163, 0.44367529]}
  cluster_noise_free_m: {T1: [-0.0612136211, 0.0781058827, 0.242625], T2: [-0.0825054307, 0.131225859, 0.200067466], T3: [-0.115241589, 0.137469354, 0.259420841]}
trials:
  - id: T01
    plane: vertical
    excitation: slow
    rom_deg: 60
    seed: 11900894676128555692
    gyro_bias_rad_s: {femur: [-0.00691402254, -0.000168728967, 0.00196908915], tibia: [0.00808575969, -0.00640015547, 0.00795376671]}
    acc_bias_m_s2: {femur: [-0.00569964127, 0.0115957584, -0.0145719811], tibia: [-0.0190540082, 0.0131392807, -0.00967899796]}
    mean_rate_rad_s: {femur: 0.715183625, tibia: 0.707087838}
    sd_rate_rad_s: {femur: 0.485693438, tibia: 0.400804588}
    flexion_deg: {min: 4.23587385, max: 65.8609557, range: 61.6250819}
    adduction_range_deg: 3.50501485
    internal_rotation_range_deg: 10.4986837
    rate_scale: 4.90488793
    gaps: {count: 4, samples: 21}
  - id: T02
    plane: vertical
    excitation: slow
    rom_deg: 110
    seed: 3959282591284032046
    gyro_bias_rad_s: {femur: [0.00532866272, 0.00750624351, -0.00802514486], tibia: [0.00722692033, -0.00247060576, 0.00756119029]}
    acc_bias_m_s2: {femur: [-0.00887615597, -0.00676776984, 0.0194236411], tibia: [0.00447429805, 0.016082661, -0.0169000872]}
    mean_rate_rad_s: {femur: 0.710270581, tibia: 0.696160918}
    sd_rate_rad_s: {femur: 0.430458927, tibia: 0.369893091}
    flexion_deg: {min: 3.75864604, max: 115.868812, range: 112.110166}
    adduction_range_deg: 4.12182923
    internal_rotation_range_deg: 12.4507679
    rate_scale: 2.99705827
    gaps: {count: 9, samples: 49}
  - id: T03
    plane: vertical
    excitation: fast
    rom_deg: 60
    seed: 8308936453167622109
    gyro_bias_rad_s: {femur: [-0.00432110609, 0.000685820553, -0.00605460645], tibia: [-0.00810841386, 0.00506385116, 0.000131931316]}
    acc_bias_m_s2: {femur: [0.0110207524, -0.00916076664, 0.00982614758], tibia: [-0.00207250057, 0.0139126093, 0.0119541857]}
    mean_rate_rad_s: {femur: 1.51695004, tibia: 1.58587995}
    sd_rate_rad_s: {femur: 0.979594666, tibia: 0.966858411}
    flexion_deg: {min: 3.81203306, max: 66.0660114, range: 62.2539783}
    adduction_range_deg: 4.18580089
    internal_rotation_range_deg: 12.3148444
    rate_scale: 6.00587948
    gaps: {count: 9, samples: 44}
  - id: T04
    plane: vertical
    excitation: fast
    rom_deg: 110
    seed: 16176318852359420799
    gyro_bias_rad_s: {femur: [-0.00850949736, 0.000187074087, 0.00817943181], tibia: [-0.000826339546, -0.000579866638, -0.00293441561]}
    acc_bias_m_s2: {femur: [-0.0103863355, -0.00862035605, 0.00883803659], tibia: [0.0181887528, 0.00486690747, -0.0144933125]}
    mean_rate_rad_s: {femur: 1.43232984, tibia: 1.59637573}
    sd_rate_rad_s: {femur: 0.892797328, tibia: 0.973079863}
    flexion_deg: {min: 4.09073612, max: 115.941739, range: 111.851003}
    adduction_range_deg: 4.6101933
    internal_rotation_range_deg: 11.147806
    rate_scale: 3.21783777
    gaps: {count: 8, samples: 35}
  - id: T05
    plane: vertical
    excitation: mixed
    rom_deg: 60
    seed: 8896742178431270185
    gyro_bias_rad_s: {femur: [-0.00855369922, 0.00765264933, 0.00557594914], tibia: [0.000536608111, 0.00500121567, 0.00350036982]}
    acc_bias_m_s2: {femur: [0.00638647316, 0.00378802822, -0.000194328808], tibia: [0.00962358523, 8.36827779e-05, -0.0104107028]}
    mean_rate_rad_s: {femur: 1.07032458, tibia: 1.1033544}
    sd_rate_rad_s: {femur: 0.760032344, tibia: 0.76149387}
    flexion_deg: {min: 3.95212126, max: 65.8395015, range: 61.8873803}
    adduction_range_deg: 4.79618624
    internal_rotation_range_deg: 11.3466468
    rate_scale: 5.76484275
    gaps: {count: 7, samples: 35}
  - id: T06
    plane: vertical
    excitation: mixed
    rom_deg: 110
    seed: 16100525100942595688
    gyro_bias_rad_s: {femur: [-0.00420697282, -0.000521904613, -0.00447231441], tibia: [0.0020617473, 0.000578764168, 0.00777107552]}
    acc_bias_m_s2: {femur: [-0.00463934448, -0.00468049569, -0.00211776043], tibia: [-0.0162165947, -0.0181043737, -0.00521358555]}
    mean_rate_rad_s: {femur: 1.18213454, tibia: 1.20643906}
    sd_rate_rad_s: {femur: 0.787319041, tibia: 0.79326849}
    flexion_deg: {min: 4.27057512, max: 115.591218, range: 111.320643}
    adduction_range_deg: 4.62505734
    internal_rotation_range_deg: 11.7058925
    rate_scale: 3.29896142
    gaps: {count: 6, samples: 33}
  - id: T07
    plane: horizontal
    excitation: slow
    rom_deg: 60
    seed: 15331557282485646534
    gyro_bias_rad_s: {femur: [0.00394225184, -0.00409822236, -0.00443373373], tibia: [-0.0003242533, 0.00780902504, -0.00202050361]}
    acc_bias_m_s2: {femur: [0.0105523417, -0.00368770215, -0.0101303847], tibia: [0.00711215446, 0.000910468198, 0.0168600988]}
    mean_rate_rad_s: {femur: 0.679741725, tibia: 0.728950949}
    sd_rate_rad_s: {femur: 0.40591241, tibia: 0.397340768}
    flexion_deg: {min: 4.01246409, max: 66.3690099, range: 62.3565458}
    adduction_range_deg: 4.06916712
    internal_rotation_range_deg: 12.6838274
    rate_scale: 5.19931659
    gaps: {count: 7, samples: 37}
  - id: T08
    plane: horizontal
    excitation: slow
    rom_deg: 110
    seed: 10505640227330941102
    gyro_bias_rad_s: {femur: [-0.00130352195, -0.00217821032, 0.00758060117], tibia: [-0.00627272474, 0.00370017243, 0.00445307373]}
    acc_bias_m_s2: {femur: [0.0134774508, 0.0174974943, 0.000724155395], tibia: [0.00664828172, 0.0126588629, 0.00674109183]}
    mean_rate_rad_s: {femur: 0.69626007, tibia: 0.711525329}
    sd_rate_rad_s: {femur: 0.400063652, tibia: 0.396246547}
    flexion_deg: {min: 3.92943103, max: 115.948218, range: 112.018787}
    adduction_range_deg: 5.79325087
    internal_rotation_range_deg: 10.966417
    rate_scale: 2.60073487
    gaps: {count: 7, samples: 26}
  - id: T09
    plane: horizontal
    excitation: fast
    rom_deg: 60
    seed: 15209006132388663084
    gyro_bias_rad_s: {femur: [-0.00748069213, 0.00826154369, -0.00555481648], tibia: [-0.000250957778, -0.00294015056, -0.00715825931]}
    acc_bias_m_s2: {femur: [-0.00284141234, -0.018042678, 0.0152400204], tibia: [0.0121077041, -0.00312327173, -0.011510485]}
    mean_rate_rad_s: {femur: 1.47933405, tibia: 1.51937384}
    sd_rate_rad_s: {femur: 0.881957513, tibia: 0.891164798}
    flexion_deg: {min: 3.9282904, max: 66.1844822, range: 62.2561918}
    adduction_range_deg: 4.29987386
    internal_rotation_range_deg: 11.5537098
    rate_scale: 5.99778081
    gaps: {count: 11, samples: 61}
  - id: T10
    plane: horizontal
    excitation: fast
    rom_deg: 110
    seed: 5341611806607927707
    gyro_bias_rad_s: {femur: [-0.000101571267, -0.000468553299, 0.00657769579], tibia: [-0.00243868325, 0.00295293065, 0.0059419841]}
    acc_bias_m_s2: {femur: [0.0118707466, -0.018496857, -0.0123740985], tibia: [-0.0127876285, 0.0172718246, 0.0170385247]}
    mean_rate_rad_s: {femur: 1.4992524, tibia: 1.49956928}
    sd_rate_rad_s: {femur: 0.889438412, tibia: 0.841195657}
    flexion_deg: {min: 3.90209052, max: 116.100955, range: 112.198864}
    adduction_range_deg: 5.75038759
    internal_rotation_range_deg: 11.3075887
    rate_scale: 3.2177246
    gaps: {count: 9, samples: 43}
  - id: T11
    plane: horizontal
    excitation: mixed
    rom_deg: 60
    seed: 2563580213450704139
    gyro_bias_rad_s: {femur: [-0.00117659055, 0.0043624652, 0.00290232745], tibia: [-0.00350141258, -0.00803646658, -0.00514189722]}
    acc_bias_m_s2: {femur: [-0.000822010154, -0.00664630554, 0.0134181291], tibia: [0.00247680232, 0.0143354528, 0.00328580193]}
    mean_rate_rad_s: {femur: 1.02761131, tibia: 1.03941644}
    sd_rate_rad_s: {femur: 0.652631317, tibia: 0.651117137}
    flexion_deg: {min: 4.17119669, max: 65.9675632, range: 61.7963665}
    adduction_range_deg: 4.53974642
    internal_rotation_range_deg: 10.4681737
    rate_scale: 5.77488018
    gaps: {count: 8, samples: 44}
  - id: T12
    plane: horizontal
    excitation: mixed
    rom_deg: 110
    seed: 11701501841083244466
    gyro_bias_rad_s: {femur: [-0.00809769795, 0.00138872651, -0.00187295653], tibia: [0.000729793612, -0.00520959741, 0.000542164822]}
    acc_bias_m_s2: {femur: [0.00414301273, 0.0150611941, -0.00125201751], tibia: [0.0117532734, -0.00358884325, 0.00865239932]}
    mean_rate_rad_s: {femur: 1.07130744, tibia: 1.14650145}
    sd_rate_rad_s: {femur: 0.72272083, tibia: 0.685086368}
    flexion_deg: {min: 4.25759418, max: 116.026763, range: 111.769168}
    adduction_range_deg: 4.91217818
    internal_rotation_range_deg: 11.2205084
    rate_scale: 3.06739953
    gaps: {count: 8, samples: 40}
  - id: T13
    plane: mixed
    excitation: slow
    rom_deg: 60
    seed: 13464961939838053660
    gyro_bias_rad_s: {femur: [0.00064082921, 0.00268182857, 0.00182337988], tibia: [0.0086067079, -0.00606821972, -0.00119399215]}
    acc_bias_m_s2: {femur: [-0.00653133661, 0.0145470457, 0.0115376442], tibia: [0.00638947417, 0.0144287594, 0.00448172032]}
    mean_rate_rad_s: {femur: 0.660488084, tibia: 0.748629404}
    sd_rate_rad_s: {femur: 0.356955555, tibia: 0.382106227}
    flexion_deg: {min: 3.88480119, max: 65.7822458, range: 61.8974446}
    adduction_range_deg: 3.76821117
    internal_rotation_range_deg: 9.95407409
    rate_scale: 4.56887728
    gaps: {count: 5, samples: 20}
  - id: T14
    plane: mixed
    excitation: slow
    rom_deg: 110
    seed: 9054455497672703974
    gyro_bias_rad_s: {femur: [-0.000785697366, -0.000512957895, 0.00746541025], tibia: [0.00250001119, -0.00817435, 0.0042033362]}
    acc_bias_m_s2: {femur: [-0.0148406626, -0.00242992415, 0.00672797037], tibia: [0.0144153846, 0.01415214, -0.00752757388]}
    mean_rate_rad_s: {femur: 0.709453706, tibia: 0.691926237}
    sd_rate_rad_s: {femur: 0.394993151, tibia: 0.348657715}
    flexion_deg: {min: 4.16466516, max: 115.444736, range: 111.280071}
    adduction_range_deg: 5.54494966
    internal_rotation_range_deg: 10.5431031
    rate_scale: 2.65610233
    gaps: {count: 10, samples: 47}
  - id: T15
    plane: mixed
    excitation: fast
    rom_deg: 60
    seed: 9684032577846050089
    gyro_bias_rad_s: {femur: [-1.79519214e-05, 0.00141441457, -0.0030642005], tibia: [-0.00140276552, -0.00353612374, -0.00551519729]}
    acc_bias_m_s2: {femur: [-0.00947432907, -0.0157342272, -0.0193469269], tibia: [0.00176959868, 0.00453192662, 0.00421648]}
    mean_rate_rad_s: {femur: 1.48555727, tibia: 1.52171011}
    sd_rate_rad_s: {femur: 0.87943682, tibia: 0.8877773}
    flexion_deg: {min: 4.17464744, max: 66.2751642, range: 62.1005168}
    adduction_range_deg: 4.35084419
    internal_rotation_range_deg: 10.9955943
    rate_scale: 5.77913773
    gaps: {count: 8, samples: 41}
  - id: T16
    plane: mixed
    excitation: fast
    rom_deg: 110
    seed: 11043340444576143596
    gyro_bias_rad_s: {femur: [0.000104384716, 0.00301360193, -6.43453734e-05], tibia: [0.00669286412, -0.000140732369, -0.00332852231]}
    acc_bias_m_s2: {femur: [0.00466299216, 0.00992161822, 0.00511969001], tibia: [0.00188942018, 0.00413081995, 0.0109939284]}
    mean_rate_rad_s: {femur: 1.47067805, tibia: 1.52725129}
    sd_rate_rad_s: {femur: 0.846127367, tibia: 0.912629198}
    flexion_deg: {min: 4.29196044, max: 115.829486, range: 111.537526}
    adduction_range_deg: 4.98951228
    internal_rotation_range_deg: 12.1534365
    rate_scale: 3.12739299
    gaps: {count: 12, samples: 61}
  - id: T17
    plane: mixed
    excitation: mixed
    rom_deg: 60
    seed: 14621034489471640407
    gyro_bias_rad_s: {femur: [0.00806183094, 0.00618122154, 0.00343399111], tibia: [0.00715139327, -0.0083683383, -0.00336717719]}
    acc_bias_m_s2: {femur: [-0.00992235109, -0.0127775531, 0.00287618802], tibia: [-0.00164788621, 0.0191595195, 0.0119832796]}
    mean_rate_rad_s: {femur: 1.19092136, tibia: 1.23787743}
    sd_rate_rad_s: {femur: 0.738958797, tibia: 0.754337453}
    flexion_deg: {min: 3.96222644, max: 66.0535183, range: 62.0912919}
    adduction_range_deg: 3.85823976
    internal_rotation_range_deg: 10.7305375
    rate_scale: 5.30055826
    gaps: {count: 8, samples: 37}
  - id: T18
    plane: mixed
    excitation: mixed
    rom_deg: 110
    seed: 1896990536793226735
    gyro_bias_rad_s: {femur: [0.00463324317, -0.00859314969, 0.00492044404], tibia: [0.00156424893, 0.00792115987, -0.0053190742]}
    acc_bias_m_s2: {femur: [-0.00588400806, -0.00487083724, 0.00658948877], tibia: [0.00229871132, 0.00249915888, -0.000231557702]}
    mean_rate_rad_s: {femur: 1.12675526, tibia: 1.12137972}
    sd_rate_rad_s: {femur: 0.674821694, tibia: 0.681608167}
    flexion_deg: {min: 4.24547746, max: 115.969773, range: 111.724296}
    adduction_range_deg: 4.83245983
    internal_rotation_range_deg: 11.8876117
    rate_scale: 3.00068712
    gaps: {count: 5, samples: 22}
config:
  preset: paper
  study_name: weygers2021-phantom
  side: left
  sample_rate_hz: 100
  trial_duration_s: 30
  rom_deg: [60, 110]
  windows: {length: 500, count: 4, offset: 0}
  geometry:
    femur_length_m: [0.4, 0.44]
    tibia_length_m: [0.36, 0.4]
    femur_condyle_width_m: [0.04, 0.05]
    tibia_condyle_width_m: [0.04, 0.05]
    condyle_line_tilt_max_deg: 3
    joint_gap_m: [0.018, 0.026]
    ct_flexion_deg: [3, 10]
    femur_pin_height_m: [0.15, 0.25]
    tibia_pin_height_m: [0.12, 0.2]
    cluster_distance_m: [0.08, 0.12]
    imu_distance_m: [0.04, 0.06]
    cluster_size_m: 0.04
    marker_jitter_m: 0.008
    markers_per_cluster: 3
  knee:
    femur_transverse_offset_deg: 1.5
    femur_frontal_offset_deg: -2.5
    tibia_sagittal_offset_deg: 2
    tibia_frontal_offset_deg: 1.5
    internal_rotation_at_110_deg: 6
    internal_rotation_scale_deg: 40
    adduction_at_110_deg: 2
    internal_rotation_rms_deg: 1.5
    adduction_rms_deg: 0.7
    secondary_band_hz: [0.2, 1.5]
    rollback_at_110_m: 0.008
    extension_deg: 5
    flexion_jitter_rms_deg: 0.5
  limb:
    hip_flexion_coupling: 0.5
    hip_flexion_rms_deg: 5
    hip_abduction_rms_deg: 2.5
    hip_rotation_rms_deg: 2.5
    hip_translation_rms_m: 0.01
    band_hz: [0.1, 1]
    plane_tilt_max_deg: 3
    mixed_plane_amplitude_deg: 90
    mixed_plane_period_s: 12
  excitation:
    slow_rate_rad_s: 0.7
    fast_rate_rad_s: 1.5
    rate_modulation: 0.3
    modulation_band_hz: [0.05, 0.4]
    mixed_period_s: [3, 7]
    mixed_transition_s: 1
    rest_s: 0.5
    ramp_s: 1
    calibration_iterations: 6
  noise:
    gyro_noise_density_rad_s_sqrt_hz: 0.0001745329
    gyro_bias_max_rad_s: 0.008726646
    acc_noise_density_m_s2_sqrt_hz: 0.00196
    acc_bias_max_m_s2: 0.02
    marker_noise_m: 0.0003
    gap_rate_per_s: 0.05
    gap_min_samples: 2
    gap_max_samples: 8
    ct_landmark_noise_m: 0.00075
    ct_marker_noise_m: 0.00025
