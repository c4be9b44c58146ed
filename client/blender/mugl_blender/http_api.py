"""The mugl-server HTTP/JSON API (docs/http.md) over the standard library.

No bpy here: every function blocks, so the add-on calls them from a worker
thread (jobs.py). Failures raise ApiError with the server's own message
(its {"code", "message"} body) or a sentence saying why the server could not
be reached. Thread-safe: no shared state.
"""

import json
import socket
import urllib.error
import urllib.parse
import urllib.request

Y_UP_FRAME = "COORDINATE_FRAME_Y_UP_CENTERED"


class ApiError(Exception):
    """A failed call, with the message to show the user."""


def base_url(address):
    """'127.0.0.1:8080' or 'http://host:port/' -> 'http://host:port'."""
    address = address.strip().rstrip("/")
    if not address:
        raise ApiError("no server address: set it in the MUGL panel")
    if "://" not in address:
        address = "http://" + address
    return address


def _error_from_http(error):
    """An ApiError carrying the server's {"code", "message"} body."""
    try:
        body = json.loads(error.read().decode("utf-8"))
        return ApiError(f"{body['code']} (HTTP {error.code}): {body['message']}")
    except (ValueError, KeyError, TypeError, OSError):
        return ApiError(f"HTTP {error.code}: {error.reason}")


def _open(url, timeout_s, body=None):
    headers = {"Accept": "application/json, application/x-ndjson"}
    data = None
    if body is not None:
        data = json.dumps(body).encode("utf-8")
        headers["Content-Type"] = "application/json"
    request = urllib.request.Request(url, data=data, headers=headers)
    try:
        return urllib.request.urlopen(request, timeout=timeout_s)
    except urllib.error.HTTPError as error:
        raise _error_from_http(error) from None
    except urllib.error.URLError as error:
        raise ApiError(f"cannot reach mugl-server at {url}: {error.reason}") from None
    except (socket.timeout, TimeoutError):
        raise ApiError(f"no answer from {url} within {timeout_s:g} s") from None
    except OSError as error:
        raise ApiError(f"cannot reach mugl-server at {url}: {error}") from None


def _read_all(response, url, timeout_s):
    try:
        with response:
            return response.read()
    except (socket.timeout, TimeoutError):
        raise ApiError(f"no answer from {url} within {timeout_s:g} s") from None
    except OSError as error:
        raise ApiError(f"the connection to {url} failed: {error}") from None


def get_json(address, path, timeout_s):
    """GET base_url(address) + path as a JSON object."""
    url = base_url(address) + path
    text = _read_all(_open(url, timeout_s), url, timeout_s)
    try:
        return json.loads(text.decode("utf-8"))
    except ValueError:
        raise ApiError(f"{url} did not answer JSON") from None


def list_action_names(address, timeout_s):
    """The class names GET /v1/actions lists, in the model's label order."""
    actions = get_json(address, "/v1/actions", timeout_s).get("actions", [])
    return [action["name"] for action in actions]


def model_info(address, timeout_s):
    """GET /v1/model: jointNames, parents, restPose (camera frame), fps."""
    return get_json(address, "/v1/model", timeout_s)


def generate_request(class_name, count, seed, viewpoint, upsample):
    """The GenerateRequest JSON the add-on sends (y-up, with rotations)."""
    return {
        "className": class_name,
        "count": int(count),
        "seed": str(int(seed)),
        "viewpoint": int(viewpoint),
        "frame": Y_UP_FRAME,
        "upsample": bool(upsample),
        "includeRotations": True,
    }


def generate(address, request, timeout_s):
    """POST /v1/motions:generate: the Motion objects of the NDJSON stream.

    The server's deadline (?timeout=) is the same as the socket's, so a busy
    or slow server answers 504 rather than leaving the caller waiting.
    """
    query = urllib.parse.urlencode({"timeout": f"{timeout_s:g}s"})
    url = f"{base_url(address)}/v1/motions:generate?{query}"
    # The socket waits a little longer than the server's deadline so that
    # the server's own 504 message arrives.
    text = _read_all(_open(url, timeout_s + 2.0, body=request), url, timeout_s)
    motions = []
    for line in text.decode("utf-8").splitlines():
        if not line.strip():
            continue
        try:
            message = json.loads(line)
        except ValueError:
            raise ApiError(f"{url} sent a line that is not JSON") from None
        if "error" in message:
            error = message["error"]
            raise ApiError(f"{error.get('code')}: {error.get('message')}")
        motions.append(message)
    if len(motions) != request["count"]:
        raise ApiError(
            f"the stream was cut: {len(motions)} of {request['count']} motions")
    return motions


def timeline_request(segments, seed, viewpoint, upsample):
    """The GenerateTimelineRequest JSON the add-on sends (y-up, with
    rotations). `segments` is a list of (class name, seconds), seconds None
    or 0 for the clip's own length (proto3 cannot carry a 0 anyway)."""
    body = []
    for class_name, seconds in segments:
        segment = {"className": class_name}
        if seconds:
            segment["seconds"] = float(seconds)
        body.append(segment)
    return {
        "segments": body,
        "seed": str(int(seed)),
        "viewpoint": int(viewpoint),
        "frame": Y_UP_FRAME,
        "upsample": bool(upsample),
        "includeRotations": True,
    }


def generate_timeline(address, request, timeout_s):
    """POST /v1/timelines:generate: the JSON answer, {"segments": [{classId,
    className, firstFrame, numFrames}], "totalFrames", "motion"}, checked:
    the segments cover the motion's frames in order. Zeros the JSON printer
    leaves out (firstFrame 0, classId 0) are filled in. The deadline as
    generate()'s."""
    query = urllib.parse.urlencode({"timeout": f"{timeout_s:g}s"})
    url = f"{base_url(address)}/v1/timelines:generate?{query}"
    text = _read_all(_open(url, timeout_s + 2.0, body=request), url, timeout_s)
    try:
        answer = json.loads(text.decode("utf-8"))
    except ValueError:
        raise ApiError(f"{url} did not answer JSON") from None
    motion = answer.get("motion")
    if not isinstance(motion, dict):
        raise ApiError(f"{url} answered no motion")
    total = int(answer.get("totalFrames", 0))
    if total < 1 or int(motion.get("numFrames", 0)) != total:
        raise ApiError(f"{url}: the motion has {motion.get('numFrames')} "
                       f"frames, the timeline {total}")
    segments = []
    end = 0
    for s in answer.get("segments", []):
        segment = {"classId": int(s.get("classId", 0)),
                   "className": s.get("className", ""),
                   "firstFrame": int(s.get("firstFrame", 0)),
                   "numFrames": int(s.get("numFrames", 0))}
        if segment["firstFrame"] != end:
            raise ApiError(f"{url}: segment {len(segments)} starts at frame "
                           f"{segment['firstFrame']}, not {end}")
        end += segment["numFrames"]
        segments.append(segment)
    if len(segments) != len(request["segments"]) or end != total:
        raise ApiError(f"{url}: {len(segments)} segments covering {end} "
                       f"frames, for {len(request['segments'])} segments "
                       f"and {total} frames")
    answer["segments"] = segments
    answer["totalFrames"] = total
    return answer
