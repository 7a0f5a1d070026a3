# No recording (metrics.json and plots only).
mode: none
plots: true
