"""Answers to the `/rosapi/*` services a rosbridge client calls to look around, as rosapi gives them.

Only what a robot-side client needs to find vimantic's topics: the topic and service lists, a topic's type,
the topics of a type, a service's type, and the time. Fields are rosapi's (ROS 1 `rosapi/srv/*.srv`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from kb.errors import NotFound

SERVICES = {
    "/rosapi/topics": "rosapi/Topics",
    "/rosapi/topic_type": "rosapi/TopicType",
    "/rosapi/topics_for_type": "rosapi/TopicsForType",
    "/rosapi/services": "rosapi/Services",
    "/rosapi/service_type": "rosapi/ServiceType",
    "/rosapi/get_time": "rosapi/GetTime",
}


def call(service: str, args: Mapping[str, Any], topics: Mapping[str, str], now: float) -> dict[str, Any]:
    """The response `values` of a rosapi service, given the topics (name -> type) this connection can see.

    Raises:
        NotFound: not one of `SERVICES`.

    >>> call("/rosapi/topic_type", {"topic": "/tf"}, {"/tf": "tf2_msgs/TFMessage"}, 0.0)
    {'type': 'tf2_msgs/TFMessage'}
    """
    names = sorted(topics)
    if service == "/rosapi/topics":
        return {"topics": names, "types": [topics[n] for n in names]}
    if service == "/rosapi/topic_type":
        return {"type": topics.get(str(args.get("topic", "")), "")}
    if service == "/rosapi/topics_for_type":
        return {"topics": [n for n in names if topics[n] == args.get("type")]}
    if service == "/rosapi/services":
        return {"services": sorted(SERVICES)}
    if service == "/rosapi/service_type":
        return {"type": SERVICES.get(str(args.get("service", "")), "")}
    if service == "/rosapi/get_time":
        secs = int(now)
        return {"time": {"secs": secs, "nsecs": int((now - secs) * 1e9)}}
    raise NotFound(f"service {service} does not exist; vimantic answers {', '.join(sorted(SERVICES))}")
