# ORB features and binary matching (plugin "orb").
cairn_add_plugin(orb
  SOURCES
    src/orb_extractor.cc
    src/orb_matcher.cc
    src/orb_plugin.cc)
