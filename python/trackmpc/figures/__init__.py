"""Figure makers, one module per layer.

Each module defines ``KINDS = {"kind": function}``; ``function(result_dir, summary)`` draws the
figures of one result directory (whose ``summary.json`` has ``"kind": "kind"``) and returns the
paths it wrote. ``python3 -m trackmpc.plot DIR`` dispatches on that field.
"""
