#!/usr/bin/env Rscript
# Reference values for the imualign statistics tests, computed with base R (r-base-core) only.
# Run from the repository root:  Rscript tests/stats/make_fixtures.R
# Writes tests/stats/fixtures/*.csv: the data sets (data.csv, long format dataset,group,value) and one file
# of results per test. Numbers are written with 17 significant digits so the C++ tests read exactly what R used.
out_dir <- file.path("tests", "stats", "fixtures")
dir.create(out_dir, showWarnings = FALSE, recursive = TRUE)
fmt <- function(v) ifelse(is.na(v), "", sprintf("%.17g", v))

datasets <- list()  # name -> list(group name -> numeric vector)
add <- function(name, ...) datasets[[name]] <<- list(...)

set.seed(20210901)
# Shapiro-Wilk: n = 3 (exact p), n = 4..11 (small-sample approximation, both coefficient branches n <= 5 and
# n > 5), n >= 12 (large-sample approximation), ties, skewed data, n = 5000 (the upper limit).
add("sw_n3", a = c(1.3, 2.9, 2.2))
add("sw_n3_b", a = round(rnorm(3), 3))
for (n in 4:11) add(sprintf("sw_n%d", n), a = rnorm(n, mean = 2, sd = 3))
add("sw_n6_exp", a = rexp(6))
add("sw_n12", a = rnorm(12))
add("sw_n20_ties", a = round(rnorm(20), 1))
add("sw_n50_exp", a = rexp(50))
add("sw_n100_unif", a = runif(100))
add("sw_n500_lognormal", a = rlnorm(500))
add("sw_n5000", a = rnorm(5000, mean = 10, sd = 2))

# Two-sample and k-sample data: unequal sizes, ties, small and large.
add("two_small", a = rnorm(5), b = rnorm(7, 1))
add("two_mid", a = rnorm(10), b = rnorm(12, 0.5))
add("two_unbalanced", a = rnorm(3), b = rnorm(8, 0.3))
add("two_49", a = rnorm(49), b = rnorm(49, 0.4))
add("two_large", a = rexp(60), b = rexp(45, 0.7))
add("two_ties", a = round(rnorm(9), 0), b = round(rnorm(11, 0.8), 0))
add("two_ties_large", a = round(rexp(70) * 2) / 2, b = round(rexp(55, 0.6) * 2) / 2)
add("two_separated", a = c(1, 2, 3, 4), b = c(5, 6, 7, 8, 9))
add("three_ties", a = round(rnorm(8), 1), b = round(rnorm(12, 0.7), 1), c = round(rnorm(6, -0.2), 1))
add("three_unequal", a = rexp(15), b = rexp(22, 0.5), c = rexp(9, 2))
add("four_groups", a = rnorm(18), b = rnorm(18, 0.2), c = rnorm(18, 0.9, 2), d = rnorm(18, 1.5, 0.5))
add("four_ties", a = round(rexp(10) * 4), b = round(rexp(14) * 4), c = round(rexp(7, 0.5) * 4),
    d = round(rexp(12, 1.5) * 4))

rows <- list()
for (name in names(datasets)) for (g in names(datasets[[name]]))
  rows[[length(rows) + 1]] <- data.frame(dataset = name, group = g, value = fmt(datasets[[name]][[g]]))
write.csv(do.call(rbind, rows), file.path(out_dir, "data.csv"), row.names = FALSE, quote = FALSE)

# --- Shapiro-Wilk -------------------------------------------------------------------------------------
sw <- do.call(rbind, lapply(grep("^sw_", names(datasets), value = TRUE), function(name) {
  x <- datasets[[name]]$a
  t <- shapiro.test(x)
  data.frame(dataset = name, n = length(x), w = fmt(t$statistic), p = fmt(t$p.value))
}))
write.csv(sw, file.path(out_dir, "shapiro_wilk.csv"), row.names = FALSE, quote = FALSE)

# --- Mann-Whitney (wilcox.test) ------------------------------------------------------------------------
two <- grep("^two_", names(datasets), value = TRUE)
mw <- list()
for (name in two) for (alt in c("two.sided", "less", "greater")) for (correct in c(TRUE, FALSE)) {
  x <- datasets[[name]]$a; y <- datasets[[name]]$b
  t <- suppressWarnings(wilcox.test(x, y, alternative = alt, correct = correct, conf.int = TRUE))
  exact <- grepl("exact", t$method)
  if (exact && !correct) next  # the continuity correction does not enter an exact test
  mw[[length(mw) + 1]] <- data.frame(dataset = name, alternative = alt, correct = as.integer(correct),
    exact = as.integer(exact), w = fmt(t$statistic), p = fmt(t$p.value),
    hl = if (exact) fmt(t$estimate) else "", ci_lo = if (exact) fmt(t$conf.int[1]) else "",
    ci_hi = if (exact) fmt(t$conf.int[2]) else "")
}
# Forced normal approximation on tie-free small data (exact = FALSE), both corrections.
for (name in c("two_small", "two_mid")) for (correct in c(TRUE, FALSE)) {
  x <- datasets[[name]]$a; y <- datasets[[name]]$b
  t <- wilcox.test(x, y, exact = FALSE, correct = correct)
  mw[[length(mw) + 1]] <- data.frame(dataset = paste0(name, "_forced_normal"), alternative = "two.sided",
    correct = as.integer(correct), exact = 0L, w = fmt(t$statistic), p = fmt(t$p.value), hl = "", ci_lo = "",
    ci_hi = "")
}
write.csv(do.call(rbind, mw), file.path(out_dir, "mann_whitney.csv"), row.names = FALSE, quote = FALSE)

# --- Exact Wilcoxon distribution (pwilcox) ----------------------------------------------------------------
pw <- expand.grid(m = c(1, 3, 7, 20, 49), n = c(2, 5, 49))
pw$q <- floor(pw$m * pw$n * rep(c(0.1, 0.3, 0.5), length.out = nrow(pw)))
pw$p <- fmt(pwilcox(pw$q, pw$m, pw$n))
write.csv(pw, file.path(out_dir, "pwilcox.csv"), row.names = FALSE, quote = FALSE)

long <- function(name) {
  d <- datasets[[name]]
  data.frame(x = unlist(d, use.names = FALSE), g = factor(rep(names(d), lengths(d)), levels = names(d)))
}
multi <- c("two_small", "two_ties", "two_large", grep("^(three|four)_", names(datasets), value = TRUE))

# --- Kruskal-Wallis -----------------------------------------------------------------------------------
kw <- do.call(rbind, lapply(multi, function(name) {
  d <- long(name)
  t <- kruskal.test(d$x, d$g)
  data.frame(dataset = name, h = fmt(t$statistic), df = t$parameter, p = fmt(t$p.value))
}))
write.csv(kw, file.path(out_dir, "kruskal_wallis.csv"), row.names = FALSE, quote = FALSE)

# --- Dunn's test, written out from Dunn (1964) since the dunn.test package is not in Debian's base R ----
# z_ij = (Rbar_i - Rbar_j) / sqrt((N(N+1)/12 - sum(t^3 - t)/(12(N-1))) (1/n_i + 1/n_j)), two-sided p.
dunn <- do.call(rbind, lapply(multi, function(name) {
  d <- long(name)
  r <- rank(d$x); N <- length(r); ties <- table(d$x)
  s2 <- N * (N + 1) / 12 - sum(ties^3 - ties) / (12 * (N - 1))
  rbar <- tapply(r, d$g, mean); n <- tapply(r, d$g, length); lv <- levels(d$g)
  out <- list()
  for (i in seq_along(lv)[-length(lv)]) for (j in (i + 1):length(lv)) {
    z <- (rbar[i] - rbar[j]) / sqrt(s2 * (1 / n[i] + 1 / n[j]))
    out[[length(out) + 1]] <- data.frame(dataset = name, group_a = lv[i], group_b = lv[j], z = z,
                                         p = 2 * pnorm(-abs(z)))
  }
  out <- do.call(rbind, out)
  out$p_holm <- p.adjust(out$p, "holm"); out$p_bonferroni <- p.adjust(out$p, "bonferroni")
  for (col in c("z", "p", "p_holm", "p_bonferroni")) out[[col]] <- fmt(out[[col]])
  out
}))
write.csv(dunn, file.path(out_dir, "dunn.csv"), row.names = FALSE, quote = FALSE)

# --- Brown-Forsythe -----------------------------------------------------------------------------------
# (1) Brown & Forsythe (1974a) robust test of equal means, as SPSS ONEWAY /STATISTICS BROWNFORSYTHE:
#     F* = sum n_i (m_i - m)^2 / sum (1 - n_i/N) s_i^2, df1 = k - 1, Satterthwaite df2 = 1 / sum c_i^2/(n_i - 1).
# (2) Brown & Forsythe (1974b) test of equal variances: one-way ANOVA on |x - median of its group| (base R lm).
bf <- do.call(rbind, lapply(multi, function(name) {
  d <- long(name)
  n <- tapply(d$x, d$g, length); m <- tapply(d$x, d$g, mean); s2 <- tapply(d$x, d$g, var); N <- sum(n)
  k <- length(n); grand <- mean(d$x)
  denom <- sum((1 - n / N) * s2)
  f_star <- sum(n * (m - grand)^2) / denom
  cc <- (1 - n / N) * s2 / denom
  df2 <- 1 / sum(cc^2 / (n - 1))
  p_means <- pf(f_star, k - 1, df2, lower.tail = FALSE)
  med <- tapply(d$x, d$g, median)
  zdev <- abs(d$x - med[as.integer(d$g)])
  a <- anova(lm(zdev ~ d$g))
  data.frame(dataset = name, f_means = fmt(f_star), df1_means = k - 1, df2_means = fmt(df2),
             p_means = fmt(p_means), f_var = fmt(a$`F value`[1]), df1_var = a$Df[1], df2_var = a$Df[2],
             p_var = fmt(a$`Pr(>F)`[1]))
}))
write.csv(bf, file.path(out_dir, "brown_forsythe.csv"), row.names = FALSE, quote = FALSE)

# --- p.adjust -------------------------------------------------------------------------------------------
p_raw <- c(0.01, 0.04, 0.03, 0.005, 0.2, 0.04, 0.6)
pa <- data.frame(p = fmt(p_raw), holm = fmt(p.adjust(p_raw, "holm")),
                 bonferroni = fmt(p.adjust(p_raw, "bonferroni")))
write.csv(pa, file.path(out_dir, "p_adjust.csv"), row.names = FALSE, quote = FALSE)

# --- Descriptives (quantile type 7, R's default) --------------------------------------------------------
desc <- do.call(rbind, lapply(c("sw_n7", "sw_n20_ties", "sw_n50_exp", "three_unequal"), function(name) {
  x <- datasets[[name]]$a
  q <- quantile(x, c(0.25, 0.5, 0.75), type = 7)
  data.frame(dataset = name, n = length(x), mean = fmt(mean(x)), sd = fmt(sd(x)), median = fmt(q[2]),
             q1 = fmt(q[1]), q3 = fmt(q[3]), min = fmt(min(x)), max = fmt(max(x)))
}))
write.csv(desc, file.path(out_dir, "descriptives.csv"), row.names = FALSE, quote = FALSE)
cat("fixtures written to", out_dir, "\n")

# --- The paper's analysis plan on a synthetic windows.csv, re-done in base R --------------------------------
# windows_synthetic.csv was written once by tests/stats/synthetic_windows.h (18 trials x 4 windows, planted
# effects) and is committed; this recomputes the plan's Mann-Whitney, Kruskal-Wallis and Shapiro-Wilk rows.
w <- read.csv(file.path(out_dir, "windows_synthetic.csv"))
component_values <- function(rows, component) {
  v <- switch(component, total = rows$err_deg, transverse = rows$err_transverse_deg,
              frontal = rows$err_frontal_deg, sagittal = rows$err_sagittal_deg)
  abs(v[!is.na(v)])
}
sel <- function(model, axis, component) component_values(w[w$model == model & w$axis == axis, ], component)
plan <- list()
add_row <- function(test, model, axis, component, factor, a, b, statistic, p)
  plan[[length(plan) + 1]] <<- data.frame(test = test, model = model, axis = axis, component = component,
                                          factor = factor, group_a = a, group_b = b, statistic = fmt(statistic),
                                          p = fmt(p))
mw_row <- function(model, axis, component, factor, a, b, x, y) {
  t <- wilcox.test(x, y)
  add_row("mann_whitney", model, axis, component, factor, a, b, t$statistic, t$p.value)
}
mw_row("", "femur_flexion", "total", "model", "hinge_norm", "hinge_rotation",
       sel("hinge_norm", "femur_flexion", "total"), sel("hinge_rotation", "femur_flexion", "total"))
for (m in c("hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca"))
  mw_row(m, "femur_flexion", "", "component", "frontal", "transverse",
         sel(m, "femur_flexion", "frontal"), sel(m, "femur_flexion", "transverse"))
mw_row("two_axes", "", "total", "axis", "femur_flexion", "tibia_rotation",
       sel("two_axes", "femur_flexion", "total"), sel("two_axes", "tibia_rotation", "total"))
mw_row("two_axes", "tibia_rotation", "", "component", "frontal", "sagittal",
       sel("two_axes", "tibia_rotation", "frontal"), sel("two_axes", "tibia_rotation", "sagittal"))
for (m in unique(w$model)) for (ax in unique(w$axis[w$model == m])) {
  comps <- if (ax == "femur_flexion") c("total", "transverse", "frontal") else c("total", "frontal", "sagittal")
  for (cp in comps) for (f in c("plane", "excitation", "rom_deg")) {
    rows <- w[w$model == m & w$axis == ax, ]
    v <- component_values(rows, cp)
    t <- kruskal.test(v, factor(rows[[f]]))
    add_row("kruskal_wallis", m, ax, cp, f, "", "", t$statistic, t$p.value)
    for (lv in unique(rows[[f]])) {
      s <- shapiro.test(component_values(rows[rows[[f]] == lv, ], cp))
      add_row("shapiro_wilk", m, ax, cp, f, format(lv), "", s$statistic, s$p.value)
    }
  }
}
write.csv(do.call(rbind, plan), file.path(out_dir, "plan_reference.csv"), row.names = FALSE, quote = FALSE)
cat("plan reference written\n")
