# api — conversions between the API's messages and the libraries' types, shared by both ends.
oldex_library(oldex_api_convert SOURCES sequence_proto.cc DEPS oldex_behavior oldex_api_proto)
