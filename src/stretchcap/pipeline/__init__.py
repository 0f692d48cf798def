"""The workflow: a campaign's samples processed, summarised per design and written out.

``sample`` (one sample's files to its result), ``design`` (a design's summary),
``campaign`` (the whole run), ``runner`` (execution, cache, hashing) and ``outputs``
(the atomic folder writer, shared with the virtual lab).
"""
