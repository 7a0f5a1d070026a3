# Write recording.rrd in the run folder.
mode: file
plots: true
