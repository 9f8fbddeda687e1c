"""The interactive studio (§4.5, Figs. 10–11): a local web app to edit trigger points and retrain controllers.

``snnctl studio`` starts it; :func:`create_app` builds the FastAPI app for one motion. The package:
:mod:`~snnctl.studio.app` (the app factory), :mod:`~snnctl.studio.routes` (the ``APIRouter`` handlers),
:mod:`~snnctl.studio.state` (the session state and every operation on it), :mod:`~snnctl.studio.security`
(Host allow-list, same-origin check, launch token), :mod:`~snnctl.studio.models` (the API's schema) and
:mod:`~snnctl.studio.engine` (every call into the search layer). The page lives in ``static/``. See
``docs/studio.md``.
"""

from snnctl.studio.app import create_app, find_node_modules

__all__ = ["create_app", "find_node_modules"]
