# clients/loadgen — oldex-loadgen, the load generator behind the server's figures.
oldex_executable(oldex-loadgen SOURCES main.cc DEPS oldex_api_convert oldex_experiments oldex_net gRPC::grpc++ CLI11::CLI11)
