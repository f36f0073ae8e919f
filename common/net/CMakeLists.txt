# net — how clients and the server secure their gRPC connections (TLS, tokens).
find_package(OpenSSL REQUIRED)
oldex_library(oldex_net SOURCES tls.cc channel.cc call.cc DEPS OpenSSL::SSL oldex_util gRPC::grpc++)
