"""Language models: the OpenAI-compatible client against a real local HTTP server, its SQLite
cache, the replay backend, the config factory and the offline Housekeep + SBERT model."""

from __future__ import annotations

import base64
import io
import json
import subprocess
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import numpy as np
import pytest
from PIL import Image

from openin_bench.llm import (
    CacheMissError,
    LanguageModel,
    LLMConfigError,
    LLMReplyError,
    LLMRequestError,
    ParsedInstruction,
    make_language_model,
)
from openin_bench.llm.cache import ReplyCache
from openin_bench.llm.offline import OfflineModel
from openin_bench.llm.openai_backend import OpenAIModel
from openin_bench.perception import rgb_histogram

KEY_ENV = "OPENIN_TEST_LLM_KEY"
KEY = "sk-test-9f8e7d6c5b4a39281706"

# ---------------------------------------------------------------- a real chat-completions server


@dataclass(frozen=True)
class Reply:
    """One answer of the test server: ``content`` as the assistant message of a 200 (the raw body
    when ``raw`` or another status), after ``delay_s`` seconds."""

    status: int = 200
    content: str = '{"probability": 0.9}'
    headers: dict = field(default_factory=dict)
    delay_s: float = 0.0
    raw: bool = False


class ChatServer:
    """OpenAI chat-completions on 127.0.0.1 (random port): records requests, replays queued answers.

    Queue items are ``Reply``s or (status, content) / (status, content, headers) tuples; an empty
    queue answers ``default`` (a content string or a ``Reply``).
    """

    def __init__(self) -> None:
        self.requests: list[dict] = []
        self.queue: deque = deque()
        self.default: str | Reply = '{"probability": 0.9}'
        server = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self):
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                server.requests.append({"path": self.path, "headers": dict(self.headers), "body": body})
                reply = server.queue.popleft() if server.queue else server.default
                if not isinstance(reply, Reply):
                    reply = Reply(*reply) if isinstance(reply, tuple) else Reply(content=reply)
                content = reply.content
                if reply.status == 200 and not reply.raw:
                    content = json.dumps(
                        {
                            "id": "x",
                            "object": "chat.completion",
                            "model": body["model"],
                            "choices": [
                                {
                                    "index": 0,
                                    "finish_reason": "stop",
                                    "message": {"role": "assistant", "content": content},
                                }
                            ],
                        }
                    )
                data = content.encode()
                time.sleep(reply.delay_s)
                try:
                    self.send_response(reply.status)
                    self.send_header("Content-Type", "application/json")
                    self.send_header("Content-Length", str(len(data)))
                    for name, value in reply.headers.items():
                        self.send_header(name, value)
                    self.end_headers()
                    self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):  # the client timed out and left
                    pass

            def log_message(self, *args):
                pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, args=(0.05,), daemon=True)
        self.thread.start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture
def server():
    s = ChatServer()
    yield s
    s.close()


@pytest.fixture
def sleeps() -> list[float]:
    return []


@pytest.fixture
def client(server, tmp_path, monkeypatch, sleeps) -> OpenAIModel:
    monkeypatch.setenv(KEY_ENV, KEY)
    return OpenAIModel(
        "test-model",
        ReplyCache(tmp_path / "llm.sqlite"),
        base_url=server.url,
        api_key_env=KEY_ENV,
        max_attempts=3,
        backoff_s=0.5,
        sleep=sleeps.append,
    )


def user_text(request: dict) -> str:
    content = request["body"]["messages"][1]["content"]
    return content if isinstance(content, str) else content[0]["text"]


def test_request_is_openai_chat_json(server, client):
    assert client.is_carrier("a wooden coffee table") == 0.9
    (req,) = server.requests
    assert req["path"] == "/v1/chat/completions"
    assert req["headers"]["Authorization"] == f"Bearer {KEY}"
    assert req["headers"]["Content-Type"] == "application/json"
    body = req["body"]
    assert body["model"] == "test-model" and body["temperature"] == 0
    assert body["response_format"] == {"type": "json_object"}
    assert [m["role"] for m in body["messages"]] == ["system", "user"]
    assert '"a wooden coffee table"' in user_text(req)


def test_typed_replies_are_parsed(server, client):
    server.queue.extend(
        [
            (200, '{"scores": [0.8, 0.1, 0.8]}'),
            (200, '```json\n{"kind": "instance", "categories": ["Mug"], "color": "Black", "carrier": "desk"}\n```'),
            (200, '{"probability": 0.25}'),
        ]
    )
    rooms = {"counter": "kitchen", "toilet": "bathroom", "mug": "kitchen"}
    assert client.rank_carriers("mug", ["counter", "toilet", "counter"], rooms) == [0.8, 0.1, 0.8]
    listing = user_text(server.requests[0])
    assert '"room": "bathroom"' in listing and "last seen in the kitchen" in listing
    parsed = client.parse_instruction("Find the black mug on the desk.", ["cup", "mug"])
    assert parsed == ParsedInstruction("instance", ("mug",), "black", "desk")
    h = np.full(24, 1 / 24, np.float32)
    assert client.same_object("a blue cup", "a blue cup", h, h) == pytest.approx(0.5 * 0.25 + 0.5 * 1.0)
    assert client.rank_carriers("mug", []) == [] and len(server.requests) == 3


def test_image_goes_as_base64_png_data_url(server, client):
    server.default = '{"description": "a blue clock"}'
    rgb = np.zeros((40, 60, 3), np.uint8)
    rgb[10:20, 30:45] = (30, 60, 220)
    mask = np.zeros((40, 60), bool)
    mask[10:20, 30:45] = True
    assert client.describe_image(rgb, mask) == "a blue clock"
    parts = server.requests[0]["body"]["messages"][1]["content"]
    assert [p["type"] for p in parts] == ["text", "image_url"]
    url = parts[1]["image_url"]["url"]
    assert url.startswith("data:image/png;base64,")
    sent = np.asarray(Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))))
    assert sent.shape == (10 + 8, 15 + 8, 3)  # cropped to the mask plus a 4 px margin
    assert (sent[4, 4] == (30, 60, 220)).all() and (sent[0, 0] == 128).all()


def test_retries_500_with_backoff_then_succeeds(server, client, sleeps):
    server.queue.extend([(500, "boom"), (503, "busy")])
    assert client.is_carrier("shelf") == 0.9
    assert len(server.requests) == 3
    assert sleeps == [0.5, 1.0]


def test_rate_limit_honours_retry_after(server, client, sleeps):
    server.queue.append((429, "slow down", {"Retry-After": "2"}))
    assert client.is_carrier("shelf") == 0.9
    assert len(server.requests) == 2 and sleeps == [2.0]


def test_gives_up_after_max_attempts_with_one_clear_error(server, client, sleeps):
    server.queue.extend([(500, f"upstream failed for key {KEY}")] * 5)
    with pytest.raises(LLMRequestError) as error:
        client.is_carrier("shelf")
    message = str(error.value)
    assert len(server.requests) == 3 and len(sleeps) == 2
    assert "failed 3 times" in message and "HTTP 500" in message and "is_carrier" in message
    assert "\n" not in message and KEY not in message and "***" in message


def test_auth_error_fails_at_once_without_leaking_the_key(server, client):
    server.queue.append((401, json.dumps({"error": {"message": f"Incorrect API key provided: {KEY}"}})))
    with pytest.raises(LLMRequestError) as error:
        client.is_carrier("shelf")
    assert len(server.requests) == 1
    assert "HTTP 401" in str(error.value) and KEY_ENV in str(error.value) and KEY not in str(error.value)


def test_malformed_replies_are_retried_then_reported(server, client, tmp_path):
    server.queue.extend([(200, "Sure! It is a carrier."), (200, '{"probability": 1.7}'), (200, '{"p": 1}')])
    with pytest.raises(LLMReplyError) as error:
        client.is_carrier("shelf")
    assert len(server.requests) == 3 and "after 3 attempts" in str(error.value)
    assert len(client.cache) == 0  # nothing invalid is cached
    server.queue.extend([(200, "not json"), (200, '{"probability": 0.4}')])
    assert client.is_carrier("shelf") == 0.4


def test_connection_refused_is_retried(tmp_path, sleeps):
    probe = ThreadingHTTPServer(("127.0.0.1", 0), BaseHTTPRequestHandler)
    port = probe.server_address[1]
    probe.server_close()  # nothing listens there now
    model = OpenAIModel(
        "m",
        ReplyCache(tmp_path / "c.sqlite"),
        base_url=f"http://127.0.0.1:{port}/v1",
        max_attempts=2,
        backoff_s=0.1,
        sleep=sleeps.append,
    )
    with pytest.raises(LLMRequestError, match="failed 2 times"):
        model.is_carrier("shelf")
    assert sleeps == [0.1]


def test_replies_are_cached_across_instances_and_processes(server, client, tmp_path, monkeypatch):
    assert client.is_carrier("shelf") == 0.9
    assert client.is_carrier("shelf") == 0.9
    assert len(server.requests) == 1
    again = OpenAIModel("test-model", ReplyCache(tmp_path / "llm.sqlite"), base_url=server.url, api_key_env=KEY_ENV)
    assert again.is_carrier("shelf") == 0.9 and len(server.requests) == 1
    other_model = OpenAIModel(
        "other-model", ReplyCache(tmp_path / "llm.sqlite"), base_url=server.url, api_key_env=KEY_ENV
    )
    other_model.is_carrier("shelf")
    assert len(server.requests) == 2  # the model name is part of the key
    code = (
        "from openin_bench.llm import make_language_model as m; import sys; "
        f"lm = m({{'backend': 'openai', 'model': 'test-model', 'base_url': sys.argv[1], "
        f"'api_key_env': '{KEY_ENV}', 'cache': sys.argv[2]}}); print(lm.is_carrier('shelf'))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, server.url, str(tmp_path / "llm.sqlite")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "0.9" and len(server.requests) == 2
    for path in tmp_path.glob("llm.sqlite*"):  # the database and its WAL
        assert KEY.encode() not in path.read_bytes()


def test_cache_is_safe_for_several_processes(tmp_path):
    path = str(tmp_path / "shared.sqlite")
    code = (
        "import sys; from openin_bench.llm.cache import ReplyCache; c = ReplyCache(sys.argv[1]); "
        "[c.put(f'{sys.argv[2]}-{i}', 'm', 'is_carrier', '{\"probability\": 0.5}') for i in range(40)]"
    )
    procs = [subprocess.Popen([sys.executable, "-c", code, path, str(w)]) for w in range(4)]
    assert [p.wait() for p in procs] == [0, 0, 0, 0]
    assert len(ReplyCache(path)) == 160


def test_replay_answers_from_the_cache_and_fails_on_a_miss(server, client, tmp_path):
    server.default = '{"kind": "demand", "categories": ["cup", "bottle"], "color": null, "carrier": null}'
    recorded = client.parse_instruction("I'm thirsty.", ["cup", "bottle", "book"])
    replay = make_language_model({"backend": "replay", "model": "test-model", "cache": str(tmp_path / "llm.sqlite")})
    assert isinstance(replay, LanguageModel)
    assert replay.parse_instruction("I'm thirsty.", ["cup", "bottle", "book"]) == recorded
    assert len(server.requests) == 1
    with pytest.raises(CacheMissError, match="rank_carriers"):
        replay.rank_carriers("cup", ["counter"])
    with pytest.raises(LLMConfigError, match="cache not found"):
        make_language_model({"backend": "replay", "model": "m", "cache": str(tmp_path / "missing.sqlite")})


@pytest.mark.parametrize(
    "config, field",
    [
        ({"backend": "openai"}, "model"),
        ({"backend": "openai", "model": "m", "api_key": "sk-x"}, "api_key"),
        ({"backend": "offline", "temperature": 0.7}, "temperature"),
        ({"backend": "openai", "model": "m", "max_attempts": 0}, "max_attempts"),
        ({"backend": "claude"}, "backend"),
        (["offline"], "mapping"),
    ],
)
def test_factory_rejects_bad_configs_in_one_line(config, field):
    with pytest.raises(LLMConfigError) as error:
        make_language_model(config)
    assert field in str(error.value) and "\n" not in str(error.value)


# ---------------------------------------------------------------- offline: Housekeep + SBERT + pixels


@pytest.fixture(scope="module")
def offline() -> OfflineModel:
    model = make_language_model(None)
    assert isinstance(model, OfflineModel) and isinstance(model, LanguageModel)
    return model


def test_offline_ranks_carriers_by_housekeep_commonsense(offline):
    carriers = ["counter", "dining table", "bed", "toilet"]
    cup = dict(zip(carriers, offline.rank_carriers("a red cup", carriers)))
    assert min(cup["counter"], cup["dining table"]) > max(cup["bed"], cup["toilet"])
    book = offline.rank_carriers("book", ["shelf", "stove"])
    assert book[0] > book[1]
    repeated = offline.rank_carriers("cup", ["counter", "counter", "toilet"])
    assert repeated[0] == repeated[1] and len(repeated) == 3


def test_housekeep_answers_are_kept_by_their_strings(offline, monkeypatch):
    """A repeated match or plausibility is the first answer, without asking the encoder again, and
    equal to a fresh table's; the shared arrays are read only."""
    from openin_bench.llm.housekeep import Housekeep

    housekeep = offline.housekeep
    pairs = [("mug", "counter", "kitchen"), ("mug", "counter", None), ("book", "shelf", "bedroom")]
    first = [housekeep.plausibility(*p) for p in pairs]
    asked = []
    monkeypatch.setattr(housekeep.encoder, "encode", lambda texts: asked.append(texts))
    assert [housekeep.plausibility(*p) for p in pairs] == first and asked == []
    monkeypatch.undo()
    fresh = Housekeep(offline.encoder)
    assert [fresh.plausibility(*p) for p in pairs] == first
    match = housekeep.match("mug", "objects")
    assert match is housekeep.match("mug", "objects") and not match.weight.flags.writeable
    with pytest.raises(ValueError):
        match.index[0] = 0


def test_offline_same_room_principle(offline):
    rooms = {"side table": "living room", "counter": "kitchen"}
    seen_in_kitchen = offline.rank_carriers("mug", ["side table", "counter"], {**rooms, "mug": "kitchen"})
    seen_in_living = offline.rank_carriers("mug", ["side table", "counter"], {**rooms, "mug": "living room"})
    assert seen_in_kitchen[0] < seen_in_living[0] and seen_in_kitchen[1] > seen_in_living[1]


def test_offline_is_carrier(offline):
    assert offline.is_carrier("dining table") > 0.5 > offline.is_carrier("cup")
    assert offline.is_carrier("a wooden shelf") > offline.is_carrier("a black ceramic mug")
    # a word shared with an object name ("phone stand") does not make a tv stand an object
    assert offline.is_carrier("tv stand") > 0.5 > offline.is_carrier("phone")


def test_offline_parses_instructions(offline):
    assert offline.parse_instruction("Find the black mug on the desk.") == ParsedInstruction(
        "instance", ("mug",), "black", "desk"
    )
    assert offline.parse_instruction("Where is a cup?") == ParsedInstruction("semantic", ("cup",))
    assert offline.parse_instruction("Go to the gray laptop.") == ParsedInstruction("instance", ("laptop",), "grey")
    assert offline.parse_instruction("Where is my cellphone?").categories == ("phone",)
    thirsty = offline.parse_instruction("I'm thirsty.")
    assert thirsty.kind == "demand" and {"cup", "mug", "bottle"} <= set(thirsty.categories[:3])
    read = offline.parse_instruction("I want to read something.", ["cup", "book", "phone"])
    assert read == ParsedInstruction("demand", ("book",))


def test_offline_describes_pixels_by_colour(offline):
    rgb = np.full((30, 30, 3), 240, np.uint8)
    rgb[8:20, 8:20] = (35, 60, 190)
    mask = np.zeros((30, 30), bool)
    mask[8:20, 8:20] = True
    assert "blue" in offline.describe_image(rgb, mask)
    assert offline.describe_image(rgb) == "a white object"  # unmasked, the light background dominates
    assert offline.describe_image(np.full((4, 4, 3), (230, 110, 20), np.uint8)) == "an orange object"


def test_offline_describes_from_the_most_confident_detection(offline):
    from openin_bench.perception.detector import Detection, Detections

    rgb = np.full((30, 30, 3), 128, np.uint8)
    rgb[8:20, 8:20] = (200, 30, 30)
    label_image = np.full((30, 30), -1, np.int16)
    label_image[8:20, 8:20] = 1
    label_image[0:3, 0:3] = 0
    items = (
        Detection("a blue paper book", "book", 0.3, (0, 0, 3, 3), 9),
        Detection("a red ceramic mug", "mug", 0.8, (8, 8, 20, 20), 144),
    )
    # the caption's colour and the label, errors and all (a cup labelled "mug" stays a mug)
    assert offline.describe_image(rgb, detections=Detections(label_image, items)) == "a red mug"
    # no colour word in the caption: the colour of that detection's pixels
    plain = (items[0], Detection("a ceramic cup", "cup", 0.8, (8, 8, 20, 20), 144))
    assert offline.describe_image(rgb, detections=Detections(label_image, plain)) == "a red cup"
    # no detections: as before, from the pixels only
    none = offline.describe_image(rgb, detections=Detections(label_image, ()))
    assert none == offline.describe_image(rgb) and none.endswith(" object")


def test_openai_describe_image_ignores_detections(server, client):
    from openin_bench.perception.detector import Detection, Detections

    server.default = '{"description": "a blue clock"}'
    rgb = np.zeros((8, 8, 3), np.uint8)
    dets = Detections(np.zeros((8, 8), np.int16), (Detection("a red cup", "cup", 0.9, (0, 0, 8, 8), 64),))
    assert client.describe_image(rgb, detections=dets) == "a blue clock"
    assert client.describe_image(rgb) == "a blue clock"  # the same messages: answered from the cache
    assert len(server.requests) == 1


def test_offline_same_object(offline):
    same = offline.same_object("a blue ceramic cup", "a blue ceramic cup")
    assert same > offline.same_object("a blue ceramic cup", "a red ceramic cup")
    blue = np.zeros((8, 8, 3), np.uint8)
    blue[:] = (30, 60, 200)
    red = np.zeros((8, 8, 3), np.uint8)
    red[:] = (200, 30, 30)
    hb, hr = rgb_histogram(blue), rgb_histogram(red)
    assert offline.same_object("a cup", "a cup", hb, hb) > offline.same_object("a cup", "a cup", hb, hr)


def test_score_frontiers_asks_once_for_all_areas_openfmnav_style(server, client, tmp_path):
    server.queue.append((200, '{"scores": [0.5, 0.9]}'))
    assert client.score_frontiers("book", [[], ["shelf", "sofa", "lamp"]]) == [0.5, 0.9]
    (req,) = server.requests
    text = user_text(req)
    assert 'Goal: "book"' in text
    assert "Description 0: The area contains nothing." in text
    assert "Description 1: The area contains shelf, sofa, and lamp." in text
    assert "0.4 to 0.6" in text and "score is 1" in text
    assert client.score_frontiers("book", []) == [] and len(server.requests) == 1
    server.queue.append((200, '{"scores": [0.5]}'))  # one score for two areas: retried, then reported
    with pytest.raises(LLMReplyError, match="score_frontiers"):
        client.score_frontiers("cup", [["sink"], ["bed"]])
    replay = make_language_model({"backend": "replay", "model": "test-model", "cache": str(tmp_path / "llm.sqlite")})
    assert replay.score_frontiers("book", [[], ["shelf", "sofa", "lamp"]]) == [0.5, 0.9]
    with pytest.raises(CacheMissError, match="score_frontiers"):
        replay.score_frontiers("book", [["bed"]])


def test_offline_scores_frontier_areas(offline):
    empty, toilet, shelf, target, mixed = offline.score_frontiers(
        "book", [[], ["toilet"], ["shelf"], ["sofa", "book"], ["toilet", "shelf"]]
    )
    assert empty == 0.5 and target == 1.0
    assert toilet < empty < shelf and mixed == shelf  # the most telling label of the area
    assert offline.score_frontiers("cup", []) == []
