#!/usr/bin/env Rscript
# Reference values for Spearman's rank correlation test (imualign::stats::spearman) and the stratified
# Kruskal-Wallis sum (imualign::stats::stratified_kruskal_wallis), base R (r-base-core) only.
# Run from the repository root:  Rscript tests/stats/make_spearman_fixtures.R
# Writes tests/stats/fixtures/spearman_data.csv (dataset,i,x,y), spearman.csv (one row per dataset x
# alternative x exact: rho, S, p), stratified_data.csv (dataset,stratum,group,value) and stratified_kw.csv
# (H and df summed over the strata, chi-squared p). Numbers with 17 significant digits.
out_dir <- file.path("tests", "stats", "fixtures")
dir.create(out_dir, showWarnings = FALSE, recursive = TRUE)
fmt <- function(v) ifelse(is.na(v), "", sprintf("%.17g", v))

set.seed(20240514)
sets <- list()
# n <= 9: exact permutation distribution; 10..1290 without ties: Edgeworth series; ties or n > 1290: t.
for (n in 3:9) sets[[sprintf("n%d", n)]] <- { x <- rnorm(n); list(x = x, y = x + rnorm(n)) }
sets$n7_negative <- { x <- runif(7); list(x = x, y = -x + rnorm(7, sd = 0.3)) }
sets$n5_perfect <- list(x = c(1, 2, 3, 4, 5), y = c(2, 4, 8, 16, 32))
sets$n6_reversed <- list(x = 1:6 + 0.5, y = c(6, 5, 4, 3, 2, 1) * 1.1)
sets$n10 <- { x <- rnorm(10); list(x = x, y = 0.5 * x + rnorm(10)) }
sets$n20_null <- list(x = rnorm(20), y = rnorm(20))
sets$n50 <- { x <- runif(50); list(x = x, y = x^2 + rnorm(50, sd = 0.3)) }
sets$n240 <- { x <- runif(240, -4, 4); list(x = x, y = abs(x) * 0.2 + rexp(240)) }
sets$n1000_weak <- { x <- rnorm(1000); list(x = x, y = 0.05 * x + rnorm(1000)) }
sets$n1300 <- { x <- rnorm(1300); list(x = x, y = 0.1 * x + rnorm(1300)) }
sets$n12_ties <- list(x = round(rnorm(12), 0), y = round(rnorm(12), 1))
sets$n40_ties <- { x <- rep(c(250, 500), 20); list(x = x, y = round(rexp(40) + x / 500, 1)) }

data <- do.call(rbind, lapply(names(sets), function(k)
  data.frame(dataset = k, i = seq_along(sets[[k]]$x), x = fmt(sets[[k]]$x), y = fmt(sets[[k]]$y))))
write.csv(data, file.path(out_dir, "spearman_data.csv"), row.names = FALSE, quote = FALSE)

rows <- list()
for (k in names(sets)) {
  # Read back what was written, so R and C++ use bit-identical input.
  x <- as.numeric(fmt(sets[[k]]$x)); y <- as.numeric(fmt(sets[[k]]$y))
  for (alt in c("two.sided", "less", "greater")) {
    for (exact in c(TRUE, FALSE)) {
      t <- suppressWarnings(cor.test(x, y, method = "spearman", alternative = alt, exact = exact))
      rows[[length(rows) + 1]] <- data.frame(dataset = k, alternative = alt, exact = exact, n = length(x),
                                             rho = fmt(unname(t$estimate)), s = fmt(unname(t$statistic)),
                                             p = fmt(t$p.value))
    }
  }
}
write.csv(do.call(rbind, rows), file.path(out_dir, "spearman.csv"), row.names = FALSE, quote = FALSE)

# Stratified Kruskal-Wallis: strata of unequal sizes, 2 and 3 groups, ties, one stratum with a shift.
strat <- list()
strat$two_strata <- list(list(a = rnorm(6), b = rnorm(6, 1)), list(a = rnorm(5, 3), b = rnorm(7, 3.5)))
strat$three_groups <- list(list(a = rexp(8), b = rexp(8, 0.5), c = rexp(8, 2)),
                           list(a = rexp(6) + 2, b = rexp(9, 0.5) + 2, c = rexp(5, 2) + 2),
                           list(a = rexp(7), b = rexp(7), c = rexp(7)))
strat$ties <- list(list(a = round(rnorm(10), 0), b = round(rnorm(10, 0.5), 0)),
                   list(a = round(rnorm(8), 0), b = round(rnorm(8, 0.5), 0)))
sdata <- list(); srows <- list()
for (k in names(strat)) {
  h <- 0; df <- 0; n <- 0; den <- 0
  for (s in seq_along(strat[[k]])) {
    g <- strat[[k]][[s]]
    vals <- lapply(g, function(v) as.numeric(fmt(v)))
    for (gn in names(vals)) sdata[[length(sdata) + 1]] <- data.frame(dataset = k, stratum = s, group = gn,
                                                                      value = fmt(vals[[gn]]))
    t <- kruskal.test(vals)
    h <- h + unname(t$statistic); df <- df + unname(t$parameter)
    m <- length(unlist(vals)); n <- n + m; den <- den + m - 1
  }
  srows[[length(srows) + 1]] <- data.frame(dataset = k, h = fmt(h), df = df, n = n,
                                           p = fmt(pchisq(h, df, lower.tail = FALSE)), epsilon_squared = fmt(h / den))
}
write.csv(do.call(rbind, sdata), file.path(out_dir, "stratified_data.csv"), row.names = FALSE, quote = FALSE)
write.csv(do.call(rbind, srows), file.path(out_dir, "stratified_kw.csv"), row.names = FALSE, quote = FALSE)
