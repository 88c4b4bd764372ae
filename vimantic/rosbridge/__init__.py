"""rosbridge v2: vimantic as the server robots connect to (`WS /rosbridge`) and as the client that connects to
robots (client mode), speaking the original ViMantic's topics (see `ingest.ros` and `vimantic.rosbridge.topics`)."""

from vimantic.rosbridge.client import Backoff, RosbridgeClients
from vimantic.rosbridge.hub import RosbridgeHub
from vimantic.rosbridge.session import Session

__all__ = ["Backoff", "RosbridgeClients", "RosbridgeHub", "Session"]
