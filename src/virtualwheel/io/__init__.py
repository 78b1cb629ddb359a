"""Readers and writers: snapshots, VTK for ParaView, tables. Writes are atomic."""
