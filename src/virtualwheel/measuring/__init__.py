"""Measuring a surface: the dressed wheel's, or an instrument's.

- ``height_map``: the height map of a dressed sample (and a measured surface's grid);
- ``layers``: a surface layer's grain measures from a height map and the grains' tips
  (static grain count, protrusion, effective pore volume, the count against depth);
- ``areal``: ISO 25178-2 areal parameters and the material ratio curve;
- ``wheel``: every measure of one dressed sample, for each surface depth;
- ``preparation``: a measured surface prepared (crop, spikes, levelling, filling);
- ``grain_finder``: the grains of a measured surface (peaks and sphere fits);
- ``measured_surface``: every measure of one measured surface, with the same code;
- ``compare``: two surfaces side by side (output folders of run or measure, or files).
"""
