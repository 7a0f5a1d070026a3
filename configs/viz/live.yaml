# Write recording.rrd and serve it over gRPC on 127.0.0.1 only; connect with
#   rerun rerun+http://127.0.0.1:9876/proxy
mode: live
plots: true
host: 127.0.0.1
port: 9876
keep_serving: true   # after the episode, keep the server up until Ctrl-C
