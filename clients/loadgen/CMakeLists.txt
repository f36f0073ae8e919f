# clients/loadgen — oldex-loadgen, the load generator behind the server's figures.
oldex_executable(oldex-loadgen SOURCES main.cc DEPS oldex_server_core oldex_behavior CLI11::CLI11)
