"""Motion mode: the blend panel and its options, clip timelines, the playhead, skeleton views."""
