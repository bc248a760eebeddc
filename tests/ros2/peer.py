"""The independent peer: a C++ echo node on Debian's Fast DDS, built once per source hash.

Its IDL is written here from ``rosbags``' Jazzy definitions (not from spikenav's types), with
ROS 2's DDS names (``pkg::msg::dds_::Type_``), and turned into C++ by ``fastddsgen``. For every
message type it reads ``rt/spikenav_peer/in/<n>`` and writes what it read, after its own
deserialization into the generated C++ class, to ``rt/spikenav_peer/out/<n>``. For
``NavSatFix`` it also prints the latitude it read (``lat <n> %.17g``), its own reading of a field.
Fast DDS runs on UDP over 127.0.0.1 only (an interface white list, initial peer 127.0.0.1,
no shared memory).
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import tempfile
from pathlib import Path

_IDL_BASE = {
    "bool": "boolean",
    "int8": "char",
    "uint8": "octet",
    "int16": "short",
    "uint16": "unsigned short",
    "int32": "long",
    "uint32": "unsigned long",
    "int64": "long long",
    "uint64": "unsigned long long",
    "float32": "float",
    "float64": "double",
    "string": "string",
}


def _scoped(ros_type: str) -> str:
    pkg, kind, name = ros_type.split("/")
    return f"::{pkg}::{kind}::dds_::{name}_"


def _idl_type(kind, detail, Nodetype) -> tuple[str, str]:
    """(type, suffix after the member name)."""
    if kind == Nodetype.BASE:
        return _IDL_BASE[detail[0]], ""
    if kind == Nodetype.NAME:
        return _scoped(detail)[2:], ""  # fastddsgen takes no leading ::
    sub, n = detail
    inner, _ = _idl_type(sub[0], sub[1], Nodetype)
    if kind == Nodetype.ARRAY:
        return inner, f"[{n}]"
    return f"sequence<{inner}>", ""


def _deps(store, ros_type, out: list, Nodetype) -> None:
    if ros_type in out:
        return
    for _name, (kind, detail) in store.fielddefs[ros_type][1]:
        while kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            kind, detail = detail[0]
        if kind == Nodetype.NAME:
            _deps(store, detail, out, Nodetype)
    out.append(ros_type)


def idl_text(store, topic_types) -> str:
    """One IDL file with every type ``topic_types`` need, in dependency order."""
    from rosbags.typesys.store import Nodetype

    order: list[str] = []
    for t in topic_types:
        _deps(store, t, order, Nodetype)
    lines = []
    for t in order:
        pkg, kind, name = t.split("/")
        members = []
        for fname, (k, d) in store.fielddefs[t][1]:
            typ, suffix = _idl_type(k, d, Nodetype)
            members.append(f"  {typ} {fname}{suffix};")
        if not members:
            members = ["  octet structure_needs_at_least_one_member;"]
        lines.append(
            f"module {pkg} {{ module {kind} {{ module dds_ {{\nstruct {name}_ {{\n"
            + "\n".join(members)
            + "\n};\n}; }; };\n"
        )
    return "\n".join(lines)


_MAIN = r"""
#include "Peer.h"
#include "PeerPubSubTypes.h"
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::Locator_t;
using eprosima::fastrtps::rtps::IPLocator;
static std::mutex out_mutex;

template <class T> void report(const T&, int) {}
template <> void report(const sensor_msgs::msg::dds_::NavSatFix_& m, int n) {
  std::lock_guard<std::mutex> lock(out_mutex);
  std::printf("lat %d %.17g\n", n, m.latitude());
  std::fflush(stdout);
}

template <class T>
struct Echo : public DataReaderListener {
  DataWriter* writer = nullptr;
  int n = 0;
  void on_data_available(DataReader* reader) override {
    T sample;
    SampleInfo info;
    while (reader->take_next_sample(&sample, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      report(sample, n);
      writer->write(&sample);
      std::lock_guard<std::mutex> lock(out_mutex);
      std::printf("echo %d\n", n);
      std::fflush(stdout);
    }
  }
};

struct Peer {
  DomainParticipant* p;
  Publisher* pub;
  Subscriber* sub;
  std::vector<std::shared_ptr<DataReaderListener>> listeners;

  template <class T, class PST>
  void add(int n) {
    TypeSupport type(new PST());
    type.register_type(p);
    Topic* tin = p->create_topic("rt/spikenav_peer/in/" + std::to_string(n), type.get_type_name(), TOPIC_QOS_DEFAULT);
    Topic* tout = p->create_topic("rt/spikenav_peer/out/" + std::to_string(n), type.get_type_name(), TOPIC_QOS_DEFAULT);
    DataWriterQos wq = DATAWRITER_QOS_DEFAULT;
    wq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    wq.history().kind = KEEP_ALL_HISTORY_QOS;
    DataReaderQos rq = DATAREADER_QOS_DEFAULT;
    rq.reliability().kind = RELIABLE_RELIABILITY_QOS;
    rq.history().kind = KEEP_ALL_HISTORY_QOS;
    auto echo = std::make_shared<Echo<T>>();
    echo->n = n;
    echo->writer = pub->create_datawriter(tout, wq);
    listeners.push_back(echo);
    sub->create_datareader(tin, rq, echo.get());
  }
};

int main(int argc, char** argv) {
  int domain = argc > 1 ? std::atoi(argv[1]) : 0;
  DomainParticipantQos pq;
  pq.name("spikenav_fastdds_peer");
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  udp->interfaceWhiteList.push_back("127.0.0.1");
  pq.transport().user_transports.push_back(udp);
  pq.transport().use_builtin_transports = false;
  Locator_t peer;
  IPLocator::setIPv4(peer, 127, 0, 0, 1);
  pq.wire_protocol().builtin.initialPeersList.push_back(peer);
  Peer node;
  node.p = DomainParticipantFactory::get_instance()->create_participant(domain, pq);
  if (!node.p) { std::fprintf(stderr, "no participant\n"); return 3; }
  node.pub = node.p->create_publisher(PUBLISHER_QOS_DEFAULT);
  node.sub = node.p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
@ADD@
  std::printf("ready\n");
  std::fflush(stdout);
  std::string line;
  while (std::getline(std::cin, line)) {}  // until the test closes stdin
  node.p->delete_contained_entities();
  DomainParticipantFactory::get_instance()->delete_participant(node.p);
  return 0;
}
"""


def main_text(topic_types) -> str:
    adds = "\n".join(f"  node.add<{_scoped(t)}, {_scoped(t)}PubSubType>({n});" for n, t in enumerate(topic_types))
    return _MAIN.replace("@ADD@", adds)


def build(store, topic_types) -> Path:
    """The peer's executable, built (``fastddsgen``, ``g++``) unless a build of the same sources exists."""
    idl, main = idl_text(store, topic_types), main_text(topic_types)
    key = hashlib.sha256((idl + main).encode()).hexdigest()[:16]
    out = Path(tempfile.gettempdir()) / f"spikenav-fastdds-peer-{key}"
    exe = out / "peer"
    if exe.exists():
        return exe
    work = Path(tempfile.mkdtemp(prefix="peer-build-", dir=tempfile.gettempdir()))
    (work / "Peer.idl").write_text(idl)
    (work / "main.cpp").write_text(main)
    subprocess.run(
        ["fastddsgen", "-replace", "-d", str(work), str(work / "Peer.idl")],
        check=True,
        cwd=work,
        capture_output=True,
        timeout=120,
    )
    sources = ["main.cpp", "Peer.cxx", "PeerPubSubTypes.cxx"]
    jobs = [
        subprocess.Popen(
            ["g++", "-std=c++14", "-O0", "-c", src, "-o", f"{src}.o"],
            cwd=work,
            text=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        for src in sources
    ]  # in parallel
    errors = [j.communicate(timeout=600)[1] for j in jobs]
    r = subprocess.run(
        ["g++", "-o", "peer", *[f"{s}.o" for s in sources], "-lfastrtps", "-lfastcdr", "-lpthread"],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if r.returncode != 0 or any(j.returncode for j in jobs):
        raise RuntimeError(f"building the Fast DDS peer failed:\n{(''.join(errors) + r.stderr)[-3000:]}")
    try:
        os.replace(work, out)  # atomic: a concurrent build of the same key leaves one of them
    except OSError:
        pass
    return exe
