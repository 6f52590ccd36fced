"""The output layer: text tables, files (JSON, npz, CSV), figures (matplotlib, extra
``plot``) and MeshCat pages (extra ``viz``). Optional dependencies are imported only by
the functions that need them.
"""
