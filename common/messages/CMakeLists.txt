# common/messages: the core's types to and from the pipeline's protobuf messages, with validation of
# everything received. Used by the services; the core does not depend on it.
scrollgrid_module(messages
  SOURCES src/codec.cc
  DEPS scrollgrid::proto scrollgrid::edt)
