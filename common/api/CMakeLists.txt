# api — conversions between the API's messages and the libraries' types, shared by both ends.
oldex_library(oldex_api_convert SOURCES sequence_proto.cc DEPS oldex_behavior oldex_api_proto)
# What users give to classify (oldexctl classify, the web console).
oldex_library(oldex_api_queries SOURCES queries.cc DEPS oldex_dataset oldex_api_proto)
