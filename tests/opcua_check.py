#!/usr/bin/env python3
"""Independent OPC UA client for facetwin's server (tests/issue_017_opcua.rs drives it).

Uses Python asyncua (not the Rust stack the server is built on). Prints one JSON object.

  opcua_check.py read URL [--offsets S:M,...] [--sequence N] [--samples K] [--every-s T]
      Connect anonymously (security None), browse Objects to the RoofSupportSystemType
      instance and its shields, write the offsets first when asked (Offsets, then
      CurrentSequenceNumber, OPC 40569-1), then read SimulatedTime_s with every shield's
      phase and leg pressures in one Read, K times; a write to SimulatedTime_s and to a
      leg pressure is tried and its refusal reported.
  opcua_check.py secure URL PKI_DIR USER PASSWORD WORKDIR
      Against a server that requires Basic256Sha256: security None, no user, a wrong
      password, an untrusted client certificate and the right user, each tried once; the
      client's certificate is then moved from PKI_DIR/rejected to PKI_DIR/trusted (what an
      administrator does) and the right user tried again.
"""

import argparse
import asyncio
import json
import shutil
import sys
import time
from pathlib import Path

from asyncua import Client, ua

RSS_URI = "http://opcfoundation.org/UA/Mining/DevelopmentSupport/RoofSupportSystem/"
FAS_URI = "http://opcfoundation.org/UA/Mining/PELOServices/FaceAlignmentSystem/"
FACETWIN_URI = "urn:facetwin:face"
CONNECT_DEADLINE_S = 90.0


async def connect(client):
    """Connect, waiting for the server to come up (bounded)."""
    deadline = time.monotonic() + CONNECT_DEADLINE_S
    while True:
        try:
            await client.connect()
            return
        except (OSError, asyncio.TimeoutError):
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)


async def child(node, ns_uri, name, client):
    idx = await client.get_namespace_index(ns_uri)
    return await node.get_child(f"{idx}:{name}")


async def instance_of(client, parent, type_uri, type_id):
    """The child of `parent` whose type definition is (type_uri, i=type_id)."""
    idx = await client.get_namespace_index(type_uri)
    want = ua.NodeId(type_id, idx)
    for c in await parent.get_children():
        if await c.read_type_definition() == want:
            return c
    raise SystemExit(f"no instance of {type_uri} i={type_id} under {parent}")


async def browse(client):
    objects = client.nodes.objects
    face = await child(objects, FACETWIN_URI, "Face", client)
    rss = await instance_of(client, face, RSS_URI, 1002)
    fas = await instance_of(client, face, FAS_URI, 1002)
    shields_folder = await child(rss, FACETWIN_URI, "Shields", client)
    shields = sorted(await shields_folder.get_children(), key=lambda n: n.nodeid.Identifier)
    return face, rss, fas, shields


async def write_offsets(client, fas, offsets, sequence):
    await client.load_data_type_definitions()
    params = await child(fas, "http://opcfoundation.org/UA/DI/", "ParameterSet", client)
    node_offsets = await child(params, FAS_URI, "Offsets", client)
    node_seq = await child(params, FAS_URI, "CurrentSequenceNumber", client)
    values = [ua.LongwallShieldOffsetDataType(ShieldNumber=s, ShieldOffset=m) for s, m in offsets]
    await node_offsets.write_value(
        ua.DataValue(ua.Variant(values, ua.VariantType.ExtensionObject)))
    await node_seq.write_value(ua.DataValue(ua.Variant(sequence, ua.VariantType.UInt16)))
    echoed = await node_seq.read_value()
    return echoed


async def read_mode(args):
    client = Client(args.url, timeout=10)
    await connect(client)
    try:
        face, rss, fas, shields = await browse(client)
        sim_time = await child(face, FACETWIN_URI, "SimulatedTime_s", client)
        out = {"rss": rss.nodeid.to_string(), "shields": len(shields), "samples": []}
        if args.offsets:
            offsets = [(int(s), float(m)) for s, m in
                       (p.split(":") for p in args.offsets.split(","))]
            await write_offsets(client, fas, offsets, args.sequence)
            out["write"] = {"t_s": await sim_time.read_value(), "sequence": args.sequence,
                            "offsets": offsets}
        # everything but the alignment inputs is read-only
        leg = await child(shields[0], FACETWIN_URI, "Leg0Pressure_Pa", client)
        out["read_only"] = {}
        for name, node in [("SimulatedTime_s", sim_time), ("Leg0Pressure_Pa", leg)]:
            try:
                await node.write_value(ua.DataValue(ua.Variant(0.0, ua.VariantType.Double)))
                out["read_only"][name] = "written"
            except ua.UaStatusCodeError as e:
                out["read_only"][name] = type(e).__name__
        names = ["Phase", "PhaseCode", "Leg0Pressure_Pa", "Leg1Pressure_Pa"]
        nodes = [sim_time]
        for s in shields:
            for n in names:
                nodes.append(await child(s, FACETWIN_URI, n, client))
        for _ in range(args.samples):
            values = await client.read_values(nodes)
            sample = {"t_s": values[0], "shields": []}
            for k in range(len(shields)):
                v = values[1 + 4 * k: 5 + 4 * k]
                sample["shields"].append(
                    {"phase": v[0], "code": v[1], "leg0_pa": v[2], "leg1_pa": v[3]})
            out["samples"].append(sample)
            await asyncio.sleep(args.every_s)
    finally:
        await client.disconnect()
    print(json.dumps(out))


async def attempt(url, security=None, user=None, password=None):
    """Whether a session is served: connect and read SimulatedTime_s, or the refusal."""
    client = Client(url, timeout=10)
    client.application_uri = "urn:facetwin:opcua-check"
    try:
        if security:
            await client.set_security_string(security)
        if user is not None:
            client.set_user(user)
            client.set_password(password)
        await client.connect()
    except Exception as e:  # the refusal is the result
        return {"served": False, "why": f"{type(e).__name__}: {e}"[:200]}
    try:
        face = await child(client.nodes.objects, FACETWIN_URI, "Face", client)
        t = await (await child(face, FACETWIN_URI, "SimulatedTime_s", client)).read_value()
        return {"served": True, "t_s": t}
    except Exception as e:
        return {"served": False, "why": f"{type(e).__name__}: {e}"[:200]}
    finally:
        try:
            await client.disconnect()
        except Exception:
            pass


async def secure_mode(args):
    from asyncua.crypto.cert_gen import setup_self_signed_certificate
    from cryptography.x509.oid import ExtendedKeyUsageOID

    work = Path(args.workdir)
    cert, key = work / "client-cert.der", work / "client-key.pem"
    await setup_self_signed_certificate(
        key, cert, "urn:facetwin:opcua-check", "localhost",
        [ExtendedKeyUsageOID.CLIENT_AUTH], {"commonName": "facetwin-opcua-check"})
    sec = f"Basic256Sha256,SignAndEncrypt,{cert},{key}"
    # wait until the server answers at all
    probe = Client(args.url, timeout=10)
    deadline = time.monotonic() + CONNECT_DEADLINE_S
    while True:
        try:
            await probe.connect_socket()
            probe.disconnect_socket()
            break
        except OSError:
            if time.monotonic() > deadline:
                raise
            await asyncio.sleep(0.1)
    out = {
        "none": await attempt(args.url),
        "untrusted": await attempt(args.url, sec, args.user, args.password),
    }
    pki = Path(args.pki)
    moved = []
    for f in (pki / "rejected").glob("*.der"):
        shutil.move(str(f), str(pki / "trusted" / f.name))
        moved.append(f.name)
    out["trusted"] = moved
    out["anonymous"] = await attempt(args.url, sec)
    out["wrong_password"] = await attempt(args.url, sec, args.user, args.password + "x")
    out["unknown_user"] = await attempt(args.url, sec, args.user + "x", args.password)
    out["right"] = await attempt(args.url, sec, args.user, args.password)
    print(json.dumps(out))


def main():
    p = argparse.ArgumentParser()
    sub = p.add_subparsers(dest="mode", required=True)
    r = sub.add_parser("read")
    r.add_argument("url")
    r.add_argument("--offsets", default="")
    r.add_argument("--sequence", type=int, default=1)
    r.add_argument("--samples", type=int, default=5)
    r.add_argument("--every-s", type=float, default=0.3)
    s = sub.add_parser("secure")
    for a in ["url", "pki", "user", "password", "workdir"]:
        s.add_argument(a)
    args = p.parse_args()
    asyncio.run(read_mode(args) if args.mode == "read" else secure_mode(args))


if __name__ == "__main__":
    sys.exit(main())
