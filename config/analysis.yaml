# The statistical analysis plan of imualign; the default is the plan of Weygers et al. (2021), Section 2.7:
# Shapiro-Wilk on every compared group, Mann-Whitney U between models / planes / axes, Kruskal-Wallis over each
# protocol factor with post hoc tests where p < alpha. Every test is on ABSOLUTE errors (degrees) of one
# component: total (err_deg), transverse, frontal, sagittal. Windows whose model did not converge are included
# (the paper excludes none) and counted in stats.json. See docs/statistics.md. Every key is optional; unknown
# keys are errors.
analysis:
  alpha: 0.05                      # significance level (paper: p < 0.05)
  components: [total, transverse, frontal, sagittal]   # femur_flexion has no sagittal, tibia_rotation no transverse
  shapiro_wilk: true               # normality test (Royston 1995, as R's shapiro.test) of every compared group
  mann_whitney:
    alternative: two_sided         # two_sided | less | greater (H1 about group a relative to b)
    exact: auto                    # auto: exact when both n < 50 and no ties (R's wilcox.test) | always | never
    continuity_correction: true    # of the normal approximation (R's default)
    confidence_level: 0.95         # of the Hodges-Lehmann shift interval
    adjust: none                   # none (paper) | holm | bonferroni, across all Mann-Whitney rows
    comparisons:                   # model `each`: repeated for every model of the table that has both groups
      - name: hinge_norm_vs_hinge_rotation
        a: {model: hinge_norm, axis: femur_flexion, component: total}
        b: {model: hinge_rotation, axis: femur_flexion, component: total}
      - name: femur_frontal_vs_transverse
        a: {model: each, axis: femur_flexion, component: frontal}
        b: {model: each, axis: femur_flexion, component: transverse}
      - name: two_axes_femur_vs_tibia
        a: {model: two_axes, axis: femur_flexion, component: total}
        b: {model: two_axes, axis: tibia_rotation, component: total}
      - name: two_axes_tibia_frontal_vs_sagittal
        a: {model: two_axes, axis: tibia_rotation, component: frontal}
        b: {model: two_axes, axis: tibia_rotation, component: sagittal}
  kruskal_wallis:
    factors: [plane, excitation, rom_deg]   # one test per model x axis x component x factor
    models: []                     # empty: every model in the table
    post_hoc:
      only_if_significant: true    # post hoc tests only where Kruskal-Wallis p < alpha
      dunn: true                   # Dunn (1964), tie-corrected, Holm and Bonferroni rows
      brown_forsythe_means: true   # Brown-Forsythe F* of equal means (SPSS ONEWAY; the paper's reading)
      brown_forsythe_variances: true  # Brown-Forsythe median-centred Levene test of equal variances
