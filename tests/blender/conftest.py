"""The Blender add-on's tests; ``addon_session.py`` runs inside Blender's Python only (it imports bpy)."""

collect_ignore = ["addon_session.py"]
