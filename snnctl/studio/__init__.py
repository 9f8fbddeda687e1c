"""The interactive studio (§4.5, Figs. 10–11): a local web app to edit trigger points and retrain controllers.

``snnctl studio`` starts it; :func:`create_app` builds the FastAPI app for one motion. The page lives in
``static/``; every call into the search layer is in :mod:`snnctl.studio.engine`. See ``docs/studio.md``.
"""

from snnctl.studio.app import create_app, find_node_modules

__all__ = ["create_app", "find_node_modules"]
