#!/usr/bin/python3
"""Checks transgesture-serve-bench's WebSocket side against a deliberately awkward server.

Usage: bench/serve/awkward_server.py BUILD/bench/transgesture-serve-bench WAV

The server checks the client's frames (masked, the audio = the WAV looped, then the end
message, a pong, a close echoing 1000) and sends its own frames split byte by byte, several
in one write, fragmented (three frames a message), with 64-bit lengths, a ping, then done
and a close. Exit status 0 if both sides saw what they should. Not a ctest test: a check
to run by hand after changing the client (the real server is checked by scripts/bench-serve).
"""
import base64, hashlib, json, socket, struct, subprocess, sys, threading, wave

GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
SESSIONS, SECONDS, CHUNK_MS = 4, 3.3, 33
errors = []


def frame(op, payload, fin=True):
    n = len(payload)
    h = bytes([(0x80 if fin else 0) | op])
    if n < 126: h += bytes([n])
    elif n < 65536: h += bytes([126]) + struct.pack(">H", n)
    else: h += bytes([127]) + struct.pack(">Q", n)
    return h + payload


def read_frame(c, buf):
    def need(k):
        while len(buf) < k:
            d = c.recv(65536)
            if not d: raise EOFError("client closed early")
            buf.extend(d)
    need(2)
    op, masked, n, at = buf[0] & 15, buf[1] & 0x80, buf[1] & 127, 2
    if n == 126: need(4); n = struct.unpack(">H", buf[2:4])[0]; at = 4
    elif n == 127: need(10); n = struct.unpack(">Q", buf[2:10])[0]; at = 10
    if not masked: errors.append("an unmasked client frame")
    need(at + 4 + n)
    key = buf[at:at + 4]
    p = bytes(b ^ key[i & 3] for i, b in enumerate(buf[at + 4:at + 4 + n]))
    del buf[:at + 4 + n]
    return op, p


def frames_from(k, upto):  # frames k.. while their 800 samples of audio have come
    out = b""
    while (k + 1) * 1600 <= upto:
        body = struct.pack("<If", k, k / 30) + b"\0" * 600
        if k % 5 == 1: out += frame(2, body[:3], False) + frame(0, body[3:10], False) + frame(0, body[10:])
        elif k % 7 == 2: out += frame(2, body + b"\0" * 70000)
        else: out += frame(2, body)
        k += 1
    return k, out


def session(c, pcm):
    buf = bytearray()
    while b"\r\n\r\n" not in buf: buf += c.recv(4096)
    head, _, rest = bytes(buf).partition(b"\r\n\r\n")
    buf = bytearray(rest)
    key = [l.split(b":", 1)[1].strip() for l in head.split(b"\r\n") if l.lower().startswith(b"sec-websocket-key:")][0]
    accept = base64.b64encode(hashlib.sha1(key + GUID).digest())
    c.sendall(b"HTTP/1.1 101 Switching Protocols\r\nupgrade: websocket\r\nconnection: Upgrade\r\n"
              b"sec-websocket-accept: " + accept + b"\r\n\r\n")
    audio, k, ping = bytearray(), 0, "not sent"
    while True:
        op, p = read_frame(c, buf)
        if op == 10:
            ping = "answered" if p == b"hi" else "pong %r" % p
            continue
        if op == 1:
            if p != b'{"type":"end"}': errors.append("text %r" % p)
            break
        audio += p
        if ping == "not sent" and len(audio) > 16000: c.sendall(frame(9, b"hi")); ping = "sent"
        k, out = frames_from(k, len(audio))
        if k % 3 == 0:
            for i in range(len(out)): c.send(out[i:i + 1])
        else:
            c.sendall(out)
    k, out = frames_from(k, len(audio) + 1600)
    c.sendall(out + frame(1, b'{"type":"done","frames":%d}' % k) + frame(8, struct.pack(">H", 1000) + b"done"))
    if audio != bytes(pcm[i % len(pcm)] for i in range(len(audio))): errors.append("the audio is not the WAV looped")
    if ping != "answered": errors.append("ping: " + ping)
    op, p = read_frame(c, buf)
    if op != 8 or p[:2] != struct.pack(">H", 1000): errors.append("close reply %d %r" % (op, p))
    c.close()


def main():
    bench, wav_path = sys.argv[1], sys.argv[2]
    w = wave.open(wav_path)
    pcm = w.readframes(w.getnframes())
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen(SESSIONS)
    threads = []
    def serve():
        for _ in range(SESSIONS):
            c, _ = s.accept()
            threads.append(threading.Thread(target=session, args=(c, pcm)))
            threads[-1].start()
    acceptor = threading.Thread(target=serve, daemon=True)
    acceptor.start()
    r = subprocess.run([bench, "--port", str(s.getsockname()[1]), "--sessions", str(SESSIONS), "--seconds",
                        str(SECONDS), "--chunk-ms", str(CHUNK_MS), "--ramp", "0.5", "--wav", wav_path],
                       capture_output=True, text=True, timeout=60)
    acceptor.join(5)
    for t in threads: t.join(5)
    out = json.loads(r.stdout)
    if r.returncode != 0 or out["frames_received"] == 0: errors.append("client: %s %s" % (r.stdout, r.stderr))
    print("awkward_server:", "ok" if not errors else "; ".join(errors[:5]), "|", r.stdout.strip())
    sys.exit(1 if errors else 0)


main()
