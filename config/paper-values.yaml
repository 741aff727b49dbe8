# Published numbers of Weygers et al. 2021, J. Biomech. 128:110781, Section 3 (Results), shown by the report beside
# this study's numbers. Every value says where it comes from. "P<n>S<m>" = paragraph n, sentence m of Section 3.
# Absolute errors in degrees, mean ± SD over the windows of the group (paper: 72 windows = 18 trials x 4).
# Values the paper shows only in a figure are listed under figure_only and deliberately not given a number.
citation: "Weygers I, Kok M, Seel T, et al. In-vitro validation of inertial-sensor-to-bone alignment. J Biomech 2021;128:110781"

cells:
  - {model: hinge_norm, axis: femur_flexion, component: total, mean_deg: 26.07, sd_deg: 20.74, source: "Sec. 3 P1S1"}
  - {model: hinge_rotation, axis: femur_flexion, component: total, mean_deg: 8.58, sd_deg: 7.86, source: "Sec. 3 P1S1"}
  - {model: hinge_rotation, axis: femur_flexion, component: frontal, mean_deg: 12.20, sd_deg: 9.06, source: "Sec. 3 P1S2"}
  - {model: hinge_rotation, axis: femur_flexion, component: transverse, mean_deg: 4.95, sd_deg: 3.95, source: "Sec. 3 P1S2"}
  - {model: hinge_rotation, axis: femur_flexion, component: transverse, factor: plane, level: mixed, mean_deg: 2.27, sd_deg: 1.61, source: "Sec. 3 P1S4; Fig. 4"}
  - {model: hinge_rotation, axis: femur_flexion, component: transverse, factor: plane, level: vertical, mean_deg: 7.34, sd_deg: 5.17, source: "Sec. 3 P1S4; Fig. 4"}
  - {model: hinge_rotation, axis: femur_flexion, component: transverse, factor: plane, level: horizontal, mean_deg: 5.25, sd_deg: 2.29, source: "Sec. 3 P1S4; Fig. 4"}
  - {model: hinge_rotation, axis: femur_flexion, component: frontal, factor: plane, level: horizontal, mean_deg: 19.25, sd_deg: 10.22, source: "Sec. 3 P1S5; Fig. 4"}
  - {model: hinge_rotation, axis: femur_flexion, component: frontal, factor: plane, level: vertical, mean_deg: 9.03, sd_deg: 5.91, source: "Sec. 3 P1S5; Fig. 4"}
  - {model: hinge_rotation, axis: femur_flexion, component: frontal, factor: plane, level: mixed, mean_deg: 8.31, sd_deg: 6.02, source: "Sec. 3 P1S5; Fig. 4"}
  - {model: two_axes, axis: tibia_rotation, component: total, mean_deg: 10.52, sd_deg: 7.22, source: "Sec. 3 P2S1"}
  - {model: two_axes, axis: femur_flexion, component: total, mean_deg: 5.45, sd_deg: 2.86, source: "Sec. 3 P2S1"}
  - {model: two_axes, axis: femur_flexion, component: frontal, mean_deg: 7.42, sd_deg: 2.72, source: "Sec. 3 P2S2"}
  - {model: two_axes, axis: femur_flexion, component: transverse, mean_deg: 3.48, sd_deg: 1.10, source: "Sec. 3 P2S2"}
  - {model: two_axes, axis: femur_flexion, component: frontal, factor: rom_deg, level: "60", mean_deg: 8.57, sd_deg: 2.65, source: "Sec. 3 P2S4; Fig. 6"}
  - {model: two_axes, axis: femur_flexion, component: frontal, factor: rom_deg, level: "110", mean_deg: 6.28, sd_deg: 2.29, source: "Sec. 3 P2S4; Fig. 6"}
  - {model: two_axes, axis: tibia_rotation, component: frontal, factor: rom_deg, level: "60", mean_deg: 9.76, sd_deg: 2.21, source: "Sec. 3 P2S4; Fig. 6"}
  - {model: two_axes, axis: tibia_rotation, component: frontal, factor: rom_deg, level: "110", mean_deg: 7.04, sd_deg: 1.22, source: "Sec. 3 P2S4; Fig. 6"}

# The paper reports every significant p-value as "p < 0.001" (Section 3); a 'no effect' finding as p >= 0.05.
comparisons:
  - {model: hinge_norm, axis: femur_flexion, component: total, p: "< 0.001", source: "Sec. 3 P1S1 (Mann–Whitney, Eq. (2) vs Eq. (3))"}
  - {model: hinge_rotation, axis: femur_flexion, component: total, p: "< 0.001", source: "Sec. 3 P1S1 (Mann–Whitney, Eq. (2) vs Eq. (3))"}
  - {model: hinge_rotation, axis: femur_flexion, component: frontal, p: "< 0.001", source: "Sec. 3 P1S2 (Mann–Whitney, frontal vs transverse)"}
  - {model: hinge_rotation, axis: femur_flexion, component: transverse, p: "< 0.001", source: "Sec. 3 P1S2 (Mann–Whitney, frontal vs transverse)"}
  - {model: two_axes, axis: femur_flexion, component: total, p: "< 0.001", source: "Sec. 3 P2S1 (Mann–Whitney, tibia vs femur axis)"}
  - {model: two_axes, axis: tibia_rotation, component: total, p: "< 0.001", source: "Sec. 3 P2S1 (Mann–Whitney, tibia vs femur axis)"}
  - {model: two_axes, axis: femur_flexion, component: frontal, p: "< 0.001", source: "Sec. 3 P2S2 (Mann–Whitney, frontal vs transverse)"}
  - {model: two_axes, axis: femur_flexion, component: transverse, p: "< 0.001", source: "Sec. 3 P2S2 (Mann–Whitney, frontal vs transverse)"}

# Results the paper gives only graphically: no number is invented for them.
figure_only:
  - "hinge, Eq. (2): femur plane errors (transverse, frontal) and all protocol-level values (Fig. 3, grey)"
  - "hinge, Eq. (3): total error and plane errors per RoM and excitation level (Fig. 4)"
  - "two axes: tibia rotation axis sagittal and frontal errors over all windows, and the tibia frontal vs sagittal p-value (Fig. 5 C, D)"
  - "two axes: all per-level values except frontal errors per RoM (Fig. 6)"
  - "two axes (batch PCA): not in the paper (imualign's batch optimum of the same criterion)"

# One row per finding of Section 3. The rule that decides 'reproduced' is coded in lib/imualign/report/findings.cpp
# (documented in docs/report.md); here are the paper's own words and numbers.
findings:
  - id: eq2_worse_than_eq3
    sentence: "The estimated position of the underlying femur-fixed axis in the implementation (2) deviated significantly more (p < 0.001) from the truth than the estimates in implementation (3)."
    paper: "Eq. (2) 26.07 ± 20.74° vs Eq. (3) 8.58 ± 7.86°, p < 0.001"
    source: "Sec. 3 P1S1"
  - id: eq3_frontal_gt_transverse
    sentence: "With respect to (3), the estimated femur-fixed axis deviated significantly more (p < 0.001) in the frontal movement plane than in the transverse movement plane, regardless of the measurement protocol parameters."
    paper: "frontal 12.20 ± 9.06° vs transverse 4.95 ± 3.95°, p < 0.001"
    source: "Sec. 3 P1S2; Fig. 3"
  - id: eq3_no_rom_effect
    sentence: "No significant differences were found by altering the RoM (Eq. (3))."
    paper: "no significant difference (p ≥ 0.05); values in Fig. 4 only"
    source: "Sec. 3 P1S3; Fig. 4"
  - id: eq3_no_excitation_effect
    sentence: "No significant differences were found by altering the movement excitation (Eq. (3))."
    paper: "no significant difference (p ≥ 0.05); values in Fig. 4 only"
    source: "Sec. 3 P1S3; Fig. 4"
  - id: eq3_mixed_plane_lowers_transverse
    sentence: "Significantly lower (p < 0.001) errors were obtained in the transverse femur plane when the movement plane was not fixed in a vertical or horizontal position."
    paper: "mixed 2.27 ± 1.61° vs vertical 7.34 ± 5.17°, horizontal 5.25 ± 2.29°, p < 0.001"
    source: "Sec. 3 P1S4; Fig. 4"
  - id: eq3_horizontal_plane_raises_frontal
    sentence: "The estimated femur-fixed axis deviated significantly more (p < 0.001) in frontal femur plane, when the system was moved in a horizontal position, when compared to a vertical or changing position."
    paper: "horizontal 19.25 ± 10.22° vs vertical 9.03 ± 5.91°, mixed 8.31 ± 6.02°, p < 0.001"
    source: "Sec. 3 P1S5; Fig. 4"
  - id: two_axes_tibia_worse_than_femur
    sentence: "The estimated position of the tibia-fixed axis deviated significantly more (p < 0.001) from the true position than the estimated position of the femur-fixed axis, regardless of the measurement protocol parameters."
    paper: "tibia 10.52 ± 7.22° vs femur 5.45 ± 2.86°, p < 0.001"
    source: "Sec. 3 P2S1; Fig. 5"
  - id: two_axes_femur_frontal_gt_transverse
    sentence: "The estimated femur-fixed flexion axis deviated significantly (p < 0.001) more from the truth in frontal plane than in transverse plane (two axes)."
    paper: "frontal 7.42 ± 2.72° vs transverse 3.48 ± 1.10°, p < 0.001"
    source: "Sec. 3 P2S2"
  - id: two_axes_no_excitation_effect
    sentence: "No significant differences were found by altering the movement excitation (two axes)."
    paper: "no significant difference (p ≥ 0.05); values in Fig. 6 only"
    source: "Sec. 3 P2S3; Fig. 6"
  - id: two_axes_rom110_lowers_frontal
    sentence: "Estimates that were obtained during TF flexion RoM equal to 110° were significantly lower (p < 0.001) in frontal plane for both femur-fixed and tibia-fixed axes."
    paper: "femur RoM 60 8.57 ± 2.65° vs RoM 110 6.28 ± 2.29°; tibia RoM 60 9.76 ± 2.21° vs RoM 110 7.04 ± 1.22°, p < 0.001"
    source: "Sec. 3 P2S4; Fig. 6"
  - id: two_axes_mixed_plane_lowers_tibia_sagittal_femur_frontal
    sentence: "A significant decrease in errors is visible in Fig. 6 for the sagittal tibia plane and frontal femur plane when the movement plane could change over time."
    paper: "figure only (Fig. 6); no numbers or p-value in the text"
    source: "Sec. 3 P2S5; Fig. 6"
