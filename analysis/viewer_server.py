"""Meshcat's web and ZeroMQ server, bound to loopback only, ending with the process that started it.

meshcat's own server binds its web port on every interface; this module runs the same
server (``meshcat.servers.zmqserver.ZMQWebSocketBridge``) with the web port bound to
127.0.0.1 and asks the kernel to end it when its parent dies. Started by
:class:`stewart_pin.analysis.animation.LiveViewer` as ``python -m stewart_pin.analysis.viewer_server``;
it prints ``zmq_url=...`` and ``web_url=...`` like meshcat's.
"""

from __future__ import annotations

import sys
from typing import Any

LOOPBACK = "127.0.0.1"


def main() -> None:
    """Serve until terminated."""
    from meshcat.servers.zmqserver import ZMQWebSocketBridge
    from stewart_pin.analysis.parallel import die_with_parent

    die_with_parent()

    class LoopbackBridge(ZMQWebSocketBridge):  # type: ignore[misc]
        def make_app(self) -> Any:
            app = super().make_app()
            listen = app.listen
            app.listen = lambda port, **kw: listen(port, address=LOOPBACK, **kw)  # never every interface
            return app

    bridge = LoopbackBridge(host=LOOPBACK)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:  # pragma: no cover - interactive stop
        pass


if __name__ == "__main__":  # pragma: no cover - run as a subprocess
    sys.exit(main())
