# common — what the command-line clients share: the server they talk to and how (flags,
# environment, TLS, tokens).
oldex_library(oldex_client_connection SOURCES connection.cc DEPS oldex_net CLI11::CLI11)
