// A Fast DDS 2.9 C++ peer for benches/node_latency.sh and tests/it/node_fastdds.rs (built by
// benches/fastdds/build.sh against Debian's libfastrtps-dev, the types generated from the
// repository's .msg files).
//
//   nosecap_fastdds echo
//       A listener-driven DataReader of SeparationCommand on /relay_in (the node's reader QoS:
//       reliable, volatile, keep last 10) whose on_data_available writes each sample back on
//       /relay_out (the node's writer QoS: reliable, volatile, keep last 10): the C++ equivalent
//       of the bench's RustDDS `--relay` echo. Runs until SIGTERM or SIGINT.
//
//   nosecap_fastdds client [--runs N] [--first-id ID] [--target both|node|echo]
//       From one listener-driven Fast DDS client, N times (default NODE_BENCH_RUNS, else 200),
//       with command ids ID (default 1) on (the node ignores an id it has seen: give another
//       ID to run again against the same node), after one untimed command and echo:
//       - node: SeparationCommand i on /separation_command -> the node's first /cap_pose
//         (geometry_msgs/PoseStamped), then wait for its final /clearance_status of command i;
//         the topics, QoS and messages of benches/node_latency.rs's ros2-client peer (five
//         /booster_state samples first, as it sends);
//       - echo: SeparationCommand i on /relay_in -> the same sample back on /relay_out;
//       interleaved run by run with `both` (the default). Prints rows of node_latency's table
//       (p50, p99, max, samples) and the ratios node / echo. Exits 1 if a peer never matched or
//       never answered, 3 if the untimed first command's cap_pose or final clearance_status did
//       not arrive (the caller may start again with new processes).
//
//   nosecap_fastdds verify --id ID [--ns NS] [--free-flight]
//       One command for the integration tests (tests/it/node_fastdds.rs): the client's endpoints
//       and QoS under the namespace NS (default none: `/sim` gives `rt/sim/cap_pose`), run 0464's
//       booster_state (sent every 20 ms until the end), SeparationCommand ID (proximity
//       aerodynamics unless --free-flight); then prints one JSON line of what it received: the
//       final ClearanceStatus of ID (command_id, phase, detail, frame_id, min_clearance and
//       elapsed as IEEE-754 bits) and the cap_pose samples (count, first and last stamps, the
//       last one's frame_id, position and orientation bits). When the node rejects the command
//       for want of a booster state, ID+1 and ID+2 follow (`attempts` says how many were sent).
//       Exits 1 if a peer never matched or no final status arrived, 3 if the clearance_status
//       reader received nothing (not even the node's transient-local status) before the command
//       was sent, or cap_pose nothing during the run (the caller may start again).
//
// Every time is taken on the steady clock: before DataWriter::write, and in the listener's
// on_data_available (on Fast DDS's receive thread) when the answer is taken.
//
// The domain is ROS_DOMAIN_ID (default 0). Transport: UDPv4 on 127.0.0.1 only (the builtin
// transports, shared memory among them, are off), multicast discovery on loopback, as the node's
// ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; run it inside the bench's private network namespace.

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>

#include "geometry_msgs/msg/PoseStampedPubSubTypes.h"
#include "nosecap_msgs/msg/BoosterStatePubSubTypes.h"
#include "nosecap_msgs/msg/ClearanceStatusPubSubTypes.h"
#include "nosecap_msgs/msg/SeparationCommandPubSubTypes.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

using namespace eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

int domain_id()
{
    const char* d = std::getenv("ROS_DOMAIN_ID");
    if (d == nullptr || *d == '\0') {
        return 0;
    }
    char* end = nullptr;
    long v = std::strtol(d, &end, 10);
    if (*end != '\0' || v < 0 || v > 232) {
        std::fprintf(stderr, "nosecap_fastdds: ROS_DOMAIN_ID=%s is not a domain id (0-232)\n", d);
        std::exit(2);
    }
    return static_cast<int>(v);
}

DomainParticipant* participant(const char* name)
{
    DomainParticipantQos qos = PARTICIPANT_QOS_DEFAULT;
    qos.name(name);
    // UDPv4 on loopback only; no shared memory (the builtin transports are replaced).
    qos.transport().use_builtin_transports = false;
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList.push_back("127.0.0.1");
    qos.transport().user_transports.push_back(udp);
    DomainParticipant* p =
        DomainParticipantFactory::get_instance()->create_participant(domain_id(), qos);
    if (p == nullptr) {
        std::fprintf(stderr, "nosecap_fastdds: cannot create a participant on domain %d\n",
                     domain_id());
        std::exit(1);
    }
    return p;
}

// ROS 2's topic QoS in DDS form: reliable or best effort, volatile or transient local, keep last.
template <class Q>
Q ros_qos(Q q, bool reliable, bool transient_local, int depth)
{
    q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
    q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(0, 100000000);
    q.durability().kind = transient_local ? TRANSIENT_LOCAL_DURABILITY_QOS : VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    return q;
}

// The DDS topic of a ROS 2 topic name ("/cap_pose" -> "rt/cap_pose").
Topic* topic(DomainParticipant* p, const char* ros_name, TypeSupport& type)
{
    std::string name = std::string("rt") + ros_name;
    Topic* t = p->create_topic(name, type.get_type_name(), TOPIC_QOS_DEFAULT);
    if (t == nullptr) {
        std::fprintf(stderr, "nosecap_fastdds: cannot create topic %s\n", name.c_str());
        std::exit(1);
    }
    return t;
}

TypeSupport registered(DomainParticipant* p, TopicDataType* t)
{
    TypeSupport type(t);
    type.register_type(p);
    return type;
}

void wait_for_signal()
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGINT);
    int sig = 0;
    sigwait(&set, &sig);
}

// ---- echo ----

struct Echo : DataReaderListener {
    DataWriter* out = nullptr;

    void on_data_available(DataReader* reader) override
    {
        nosecap_msgs::msg::SeparationCommand c;
        SampleInfo info;
        while (reader->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) {
                out->write(&c);
            }
        }
    }
};

int echo()
{
    DomainParticipant* p = participant("fastdds_echo");
    TypeSupport cmd = registered(p, new nosecap_msgs::msg::SeparationCommandPubSubType());
    Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
    Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Echo listener;
    listener.out = pub->create_datawriter(topic(p, "/relay_out", cmd),
                                          ros_qos(DATAWRITER_QOS_DEFAULT, true, false, 10));
    DataReader* in = sub->create_datareader(topic(p, "/relay_in", cmd),
                                            ros_qos(DATAREADER_QOS_DEFAULT, true, false, 10),
                                            &listener);
    if (listener.out == nullptr || in == nullptr) {
        std::fprintf(stderr, "nosecap_fastdds echo: cannot create its reader or writer\n");
        return 1;
    }
    wait_for_signal();
    // Stop the callbacks before the listener goes out of scope.
    in->set_listener(nullptr);
    p->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(p);
    return 0;
}

// State shared between the listeners and the main thread: a mutex, and a condition the main
// thread waits on for a predicate over the state.
struct Shared {
    std::mutex m;
    std::condition_variable cv;

    template <class F>
    bool wait_until(F pred, std::chrono::milliseconds timeout)
    {
        std::unique_lock<std::mutex> l(m);
        return cv.wait_for(l, timeout, pred);
    }
};

// ---- client ----

// What the listeners saw, each answer with the steady-clock time it was taken.
struct Seen : Shared {
    // The command whose first cap_pose is awaited (0: none).
    uint32_t pending = 0;
    std::map<uint32_t, Clock::time_point> first_pose;
    std::set<uint32_t> finished;
    // Final statuses that were REJECTED, with their detail.
    std::map<uint32_t, std::string> rejected;
    std::map<uint32_t, Clock::time_point> echoed;
};

struct PoseListener : DataReaderListener {
    Seen* seen = nullptr;
    void on_data_available(DataReader* reader) override
    {
        geometry_msgs::msg::PoseStamped pose;
        SampleInfo info;
        while (reader->take_next_sample(&pose, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) {
                continue;
            }
            Clock::time_point now = Clock::now();
            std::lock_guard<std::mutex> l(seen->m);
            if (seen->pending != 0 && seen->first_pose.count(seen->pending) == 0) {
                seen->first_pose[seen->pending] = now;
                seen->cv.notify_all();
            }
        }
    }
};

struct StatusListener : DataReaderListener {
    Seen* seen = nullptr;
    void on_data_available(DataReader* reader) override
    {
        nosecap_msgs::msg::ClearanceStatus s;
        SampleInfo info;
        namespace C = nosecap_msgs::msg::ClearanceStatus_Constants;
        while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data &&
                (s.phase() == C::CLEARED || s.phase() == C::CONTACT || s.phase() == C::REJECTED)) {
                std::lock_guard<std::mutex> l(seen->m);
                seen->finished.insert(s.command_id());
                if (s.phase() == C::REJECTED) {
                    seen->rejected[s.command_id()] = s.detail();
                }
                seen->cv.notify_all();
            }
        }
    }
};

struct EchoListener : DataReaderListener {
    Seen* seen = nullptr;
    void on_data_available(DataReader* reader) override
    {
        nosecap_msgs::msg::SeparationCommand c;
        SampleInfo info;
        while (reader->take_next_sample(&c, &info) == ReturnCode_t::RETCODE_OK) {
            if (!info.valid_data) {
                continue;
            }
            Clock::time_point now = Clock::now();
            std::lock_guard<std::mutex> l(seen->m);
            seen->echoed.emplace(c.id(), now);
            seen->cv.notify_all();
        }
    }
};

double pct(std::vector<double> v, double q)
{
    std::sort(v.begin(), v.end());
    return v[static_cast<size_t>(std::lround(static_cast<double>(v.size() - 1) * q))];
}

void row(const char* name, const std::vector<double>& v, size_t misses)
{
    if (v.empty()) {
        std::printf("| %s | no samples (%zu without an answer within 5 s) | | | |\n", name, misses);
        return;
    }
    std::printf("| %s | %.1f us | %.1f us | %.1f us | %zu", name, pct(v, 0.5), pct(v, 0.99),
                pct(v, 1.0), v.size());
    if (misses > 0) {
        std::printf(" (%zu without an answer within 5 s)", misses);
    }
    std::printf(" |\n");
}

// The bench's command (benches/node_latency.rs `command`): run 0464's DV, free flight.
nosecap_msgs::msg::SeparationCommand command(uint32_t id)
{
    nosecap_msgs::msg::SeparationCommand c;
    c.id(id);
    c.delta_v(23.1648);
    c.free_flight(true);
    c.duration(0.0);
    return c;
}

bool matched(DataWriter* w)
{
    PublicationMatchedStatus s;
    return w->get_publication_matched_status(s) == ReturnCode_t::RETCODE_OK && s.current_count > 0;
}

bool matched(DataReader* r)
{
    SubscriptionMatchedStatus s;
    return r->get_subscription_matched_status(s) == ReturnCode_t::RETCODE_OK && s.current_count > 0;
}

int client(int runs, uint32_t first_id, bool node, bool relay)
{
    DomainParticipant* p = participant("fastdds_bench_client");
    TypeSupport cmd = registered(p, new nosecap_msgs::msg::SeparationCommandPubSubType());
    TypeSupport booster = registered(p, new nosecap_msgs::msg::BoosterStatePubSubType());
    TypeSupport status = registered(p, new nosecap_msgs::msg::ClearanceStatusPubSubType());
    TypeSupport pose = registered(p, new geometry_msgs::msg::PoseStampedPubSubType());
    Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
    Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Seen seen;
    PoseListener on_pose;
    StatusListener on_status;
    EchoListener on_echo;
    on_pose.seen = on_status.seen = on_echo.seen = &seen;

    // The endpoints and QoS of node_latency.rs's ros2-client peer.
    DataWriter* booster_w = nullptr;
    DataWriter* cmd_w = nullptr;
    DataReader* pose_r = nullptr;
    DataReader* status_r = nullptr;
    DataWriter* relay_in = nullptr;
    DataReader* relay_out = nullptr;
    std::vector<std::pair<const char*, bool>> missing;
    if (node) {
        booster_w = pub->create_datawriter(topic(p, "/booster_state", booster),
                                           ros_qos(DATAWRITER_QOS_DEFAULT, false, false, 10));
        cmd_w = pub->create_datawriter(topic(p, "/separation_command", cmd),
                                       ros_qos(DATAWRITER_QOS_DEFAULT, true, false, 10));
        pose_r = sub->create_datareader(topic(p, "/cap_pose", pose),
                                        ros_qos(DATAREADER_QOS_DEFAULT, true, false, 100), &on_pose);
        status_r = sub->create_datareader(topic(p, "/clearance_status", status),
                                          ros_qos(DATAREADER_QOS_DEFAULT, true, true, 100),
                                          &on_status);
    }
    if (relay) {
        relay_in = pub->create_datawriter(topic(p, "/relay_in", cmd),
                                          ros_qos(DATAWRITER_QOS_DEFAULT, true, false, 10));
        relay_out = sub->create_datareader(topic(p, "/relay_out", cmd),
                                           ros_qos(DATAREADER_QOS_DEFAULT, true, false, 100),
                                           &on_echo);
    }
    if ((node && (!booster_w || !cmd_w || !pose_r || !status_r)) ||
        (relay && (!relay_in || !relay_out))) {
        std::fprintf(stderr, "nosecap_fastdds client: cannot create its readers and writers\n");
        return 1;
    }

    auto all_matched = [&] {
        return (!node || (matched(booster_w) && matched(cmd_w) && matched(pose_r) &&
                          matched(status_r))) &&
               (!relay || (matched(relay_in) && matched(relay_out)));
    };
    Clock::time_point end = Clock::now() + std::chrono::seconds(30);
    while (!all_matched() && Clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!all_matched()) {
        std::fprintf(stderr,
                     "nosecap_fastdds client: no match within 30 s (node: booster_state %d, "
                     "separation_command %d, cap_pose %d, clearance_status %d; echo: relay_in %d, "
                     "relay_out %d)\n",
                     node && matched(booster_w), node && matched(cmd_w), node && matched(pose_r),
                     node && matched(status_r), relay && matched(relay_in),
                     relay && matched(relay_out));
        p->delete_contained_entities();
        DomainParticipantFactory::get_instance()->delete_participant(p);
        return 1;
    }
    // As node_latency.rs: half a second for the remote endpoints to settle, then the booster
    // state a command needs (benches/node_latency.rs `booster`).
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    auto send_booster_state = [&] {
        nosecap_msgs::msg::BoosterState b;
        b.dynamic_pressure(9576.051797);
        b.angle_of_attack(80.0 * M_PI / 180.0);
        b.air_density(1.2255708292);
        b.gravity(9.81456);
        for (int k = 0; k < 5; ++k) {
            booster_w->write(&b);
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
    };
    if (node) {
        send_booster_state();
    }

    const auto timeout = std::chrono::milliseconds(5000);
    // One untimed command (and echo) first, with ids after the timed ones: it shows that the
    // node answers on both topics. The booster_state samples are best effort: a node that matched
    // this client's writer after they were sent rejects the command for want of a state; then
    // they are sent again and another command follows (three in all). Now and then the
    // clearance_status reader matches and receives nothing at all (a RustDDS writer and this
    // Fast DDS participant; a reader made again in the same participant receives nothing
    // either): then the client says so and exits 3, and benches/node_latency.sh starts the part
    // again with new processes.
    uint32_t warm_id = first_id + static_cast<uint32_t>(runs);
    int resent = 0;
    for (int attempt = 0; node && attempt < 3; ++attempt) {
        uint32_t id = warm_id++;
        nosecap_msgs::msg::SeparationCommand c = command(id);
        {
            std::lock_guard<std::mutex> l(seen.m);
            seen.pending = id;
        }
        cmd_w->write(&c);
        bool warm_pose = seen.wait_until([&] { return seen.first_pose.count(id) > 0; }, timeout);
        bool warm_status = seen.wait_until([&] { return seen.finished.count(id) > 0; }, timeout);
        std::string rejected;
        {
            std::lock_guard<std::mutex> l(seen.m);
            seen.pending = 0;
            if (seen.rejected.count(id) > 0) {
                rejected = seen.rejected[id];
            }
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        if (!rejected.empty() && attempt < 2) {
            send_booster_state();
            resent++;
            continue;
        }
        std::string why;
        if (!rejected.empty()) {
            why = "the node rejected it: " + rejected;
        } else if (!warm_pose || !warm_status) {
            why = std::string("matched, nothing received within 5 s on") +
                  (warm_pose ? "" : " cap_pose") + (warm_status ? "" : " clearance_status");
        }
        if (!why.empty()) {
            std::printf("| Fast DDS C++ client: the untimed first command | %s | | | |\n",
                        why.c_str());
            for (DataReader* r : {pose_r, status_r, relay_out}) {
                if (r != nullptr) {
                    r->set_listener(nullptr);
                }
            }
            p->delete_contained_entities();
            DomainParticipantFactory::get_instance()->delete_participant(p);
            return 3;
        }
        break;
    }
    if (resent > 0) {
        std::printf("| Fast DDS C++ client: booster_state sent again (the untimed command was "
                    "rejected for want of a state) | %d times | | | |\n",
                    resent);
    }
    if (relay) {
        nosecap_msgs::msg::SeparationCommand c = command(warm_id);
        relay_in->write(&c);
        seen.wait_until([&] { return seen.echoed.count(warm_id) > 0; }, timeout);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }

    std::vector<double> node_us;
    std::vector<double> echo_us;
    size_t node_missed = 0;
    size_t echo_missed = 0;
    size_t unfinished = 0;
    auto us_since = [](Clock::time_point t0, Clock::time_point t) {
        return std::chrono::duration<double, std::micro>(t - t0).count();
    };
    for (uint32_t i = first_id; i < first_id + static_cast<uint32_t>(runs); ++i) {
        if (node) {
            nosecap_msgs::msg::SeparationCommand c = command(i);
            {
                std::lock_guard<std::mutex> l(seen.m);
                seen.pending = i;
            }
            Clock::time_point t0 = Clock::now();
            cmd_w->write(&c);
            if (seen.wait_until([&] { return seen.first_pose.count(i) > 0; }, timeout)) {
                std::lock_guard<std::mutex> l(seen.m);
                node_us.push_back(us_since(t0, seen.first_pose[i]));
            } else {
                node_missed++;
            }
            if (!seen.wait_until([&] { return seen.finished.count(i) > 0; }, timeout)) {
                unfinished++;
            }
            {
                std::lock_guard<std::mutex> l(seen.m);
                seen.pending = 0;
            }
            // The run's last poses drain (node_latency.rs waits 20 ms for them).
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
        if (relay) {
            nosecap_msgs::msg::SeparationCommand c = command(i);
            Clock::time_point t0 = Clock::now();
            relay_in->write(&c);
            if (seen.wait_until([&] { return seen.echoed.count(i) > 0; }, timeout)) {
                std::lock_guard<std::mutex> l(seen.m);
                echo_us.push_back(us_since(t0, seen.echoed[i]));
            } else {
                echo_missed++;
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
    }
    // No callback may run on `seen` while it and the listeners go out of scope.
    for (DataReader* r : {pose_r, status_r, relay_out}) {
        if (r != nullptr) {
            r->set_listener(nullptr);
        }
    }
    p->delete_contained_entities();
    DomainParticipantFactory::get_instance()->delete_participant(p);

    if (relay) {
        row("Fast DDS C++ echo round trip (listener-driven echo, Fast DDS client, same QoS)", echo_us,
            echo_missed);
    }
    if (node) {
        row("Fast DDS C++ client: node command -> first cap_pose (time_scale 0)", node_us,
            node_missed);
        if (unfinished > 0) {
            std::printf("| Fast DDS C++ client: runs without a final clearance_status within 5 s "
                        "| %zu of %d | | | |\n",
                        unfinished, runs);
        }
    }
    if (node && relay && !node_us.empty() && !echo_us.empty()) {
        std::printf("| command -> first cap_pose p50 / Fast DDS C++ echo p50 (Fast DDS client) | "
                    "%.2fx | | | |\n",
                    pct(node_us, 0.5) / pct(echo_us, 0.5));
        std::printf("| command -> first cap_pose p99 / Fast DDS C++ echo p99 (Fast DDS client) | "
                    "%.2fx | | | |\n",
                    pct(node_us, 0.99) / pct(echo_us, 0.99));
    }
    return (node && node_us.empty()) || (relay && echo_us.empty()) ? 1 : 0;
}

// ---- verify ----

// What the verify listeners saw: every cap_pose and clearance_status sample, in arrival order.
struct Received : Shared {
    std::vector<geometry_msgs::msg::PoseStamped> poses;
    std::vector<nosecap_msgs::msg::ClearanceStatus> statuses;
};

struct AllPoses : DataReaderListener {
    Received* got = nullptr;
    void on_data_available(DataReader* reader) override
    {
        geometry_msgs::msg::PoseStamped pose;
        SampleInfo info;
        while (reader->take_next_sample(&pose, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) {
                std::lock_guard<std::mutex> l(got->m);
                got->poses.push_back(pose);
                got->cv.notify_all();
            }
        }
    }
};

struct AllStatuses : DataReaderListener {
    Received* got = nullptr;
    void on_data_available(DataReader* reader) override
    {
        nosecap_msgs::msg::ClearanceStatus s;
        SampleInfo info;
        while (reader->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK) {
            if (info.valid_data) {
                std::lock_guard<std::mutex> l(got->m);
                got->statuses.push_back(s);
                got->cv.notify_all();
            }
        }
    }
};

// The IEEE-754 bits of a float64 (a JSON number is not read back exactly everywhere).
unsigned long long bits(double x)
{
    uint64_t b = 0;
    std::memcpy(&b, &x, sizeof b);
    return static_cast<unsigned long long>(b);
}

// `s` as a JSON string.
std::string json_string(const std::string& s)
{
    std::string o = "\"";
    for (unsigned char ch : s) {
        if (ch == '"' || ch == '\\') {
            o += '\\';
            o += static_cast<char>(ch);
        } else if (ch < 0x20) {
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", ch);
            o += buf;
        } else {
            o += static_cast<char>(ch);
        }
    }
    return o + "\"";
}

long long stamp_ns(const builtin_interfaces::msg::Time& t)
{
    return static_cast<long long>(t.sec()) * 1000000000LL + static_cast<long long>(t.nanosec());
}

int verify(uint32_t id, const std::string& ns, bool free_flight)
{
    DomainParticipant* p = participant("fastdds_verify_client");
    TypeSupport cmd = registered(p, new nosecap_msgs::msg::SeparationCommandPubSubType());
    TypeSupport booster = registered(p, new nosecap_msgs::msg::BoosterStatePubSubType());
    TypeSupport status = registered(p, new nosecap_msgs::msg::ClearanceStatusPubSubType());
    TypeSupport pose = registered(p, new geometry_msgs::msg::PoseStampedPubSubType());
    Publisher* pub = p->create_publisher(PUBLISHER_QOS_DEFAULT);
    Subscriber* sub = p->create_subscriber(SUBSCRIBER_QOS_DEFAULT);
    Received got;
    AllPoses on_pose;
    AllStatuses on_status;
    on_pose.got = on_status.got = &got;
    // The QoS of the client above (and of tests/peers/cyclonedds_peer.py).
    DataWriter* booster_w =
        pub->create_datawriter(topic(p, (ns + "/booster_state").c_str(), booster),
                               ros_qos(DATAWRITER_QOS_DEFAULT, false, false, 10));
    DataWriter* cmd_w = pub->create_datawriter(topic(p, (ns + "/separation_command").c_str(), cmd),
                                               ros_qos(DATAWRITER_QOS_DEFAULT, true, false, 10));
    DataReader* pose_r = sub->create_datareader(topic(p, (ns + "/cap_pose").c_str(), pose),
                                                ros_qos(DATAREADER_QOS_DEFAULT, true, false, 100),
                                                &on_pose);
    DataReader* status_r =
        sub->create_datareader(topic(p, (ns + "/clearance_status").c_str(), status),
                               ros_qos(DATAREADER_QOS_DEFAULT, true, true, 100), &on_status);
    auto finish = [&](int rc) {
        for (DataReader* r : {pose_r, status_r}) {
            if (r != nullptr) {
                r->set_listener(nullptr);
            }
        }
        p->delete_contained_entities();
        DomainParticipantFactory::get_instance()->delete_participant(p);
        return rc;
    };
    if (!booster_w || !cmd_w || !pose_r || !status_r) {
        std::fprintf(stderr, "nosecap_fastdds verify: cannot create its readers and writers\n");
        return finish(1);
    }
    auto all_matched = [&] {
        return matched(booster_w) && matched(cmd_w) && matched(pose_r) && matched(status_r);
    };
    Clock::time_point end = Clock::now() + std::chrono::seconds(30);
    while (!all_matched() && Clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!all_matched()) {
        std::fprintf(stderr,
                     "nosecap_fastdds verify: no match within 30 s (booster_state %d, "
                     "separation_command %d, cap_pose %d, clearance_status %d)\n",
                     matched(booster_w), matched(cmd_w), matched(pose_r), matched(status_r));
        return finish(1);
    }
    // The node's transient-local status (IDLE, or the last run's) shows that this reader
    // receives; without it, nothing is sent.
    if (!got.wait_until([&] { return !got.statuses.empty(); }, std::chrono::milliseconds(5000))) {
        std::fprintf(stderr, "nosecap_fastdds verify: clearance_status matched, nothing received "
                             "within 5 s (no command sent)\n");
        return finish(3);
    }
    // Run 0464's booster state (benches/node_latency.rs `booster`), every 20 ms from now on: the
    // node latches the latest one when the command arrives, and every one is the same.
    std::atomic<bool> stop{false};
    std::thread feeder([&] {
        nosecap_msgs::msg::BoosterState b;
        b.header().frame_id("srb");
        b.dynamic_pressure(9576.051797);
        b.angle_of_attack(80.0 * M_PI / 180.0);
        b.air_density(1.2255708292);
        b.gravity(9.81456);
        while (!stop.load()) {
            booster_w->write(&b);
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(500));

    namespace C = nosecap_msgs::msg::ClearanceStatus_Constants;
    // The final status of `cid` among those received after `from` (not a transient-local one of
    // an earlier command with that id, which the node ignores when it comes again).
    size_t from = 0;
    auto final_of = [&](uint32_t cid) -> const nosecap_msgs::msg::ClearanceStatus* {
        for (size_t k = from; k < got.statuses.size(); ++k) {
            const auto& s = got.statuses[k];
            if (s.command_id() == cid &&
                (s.phase() == C::CLEARED || s.phase() == C::CONTACT || s.phase() == C::REJECTED)) {
                return &s;
            }
        }
        return nullptr;
    };
    const std::string no_state = "no booster_state received yet";
    uint32_t cid = id;
    int attempts = 0;
    nosecap_msgs::msg::ClearanceStatus last;
    bool have_last = false;
    size_t poses_before = 0;
    for (; attempts < 3; ++cid) {
        attempts++;
        {
            std::lock_guard<std::mutex> l(got.m);
            poses_before = got.poses.size();
            from = got.statuses.size();
        }
        nosecap_msgs::msg::SeparationCommand c = command(cid);
        c.free_flight(free_flight);
        cmd_w->write(&c);
        bool done =
            got.wait_until([&] { return final_of(cid) != nullptr; }, std::chrono::seconds(30));
        std::lock_guard<std::mutex> l(got.m);
        if (!done) {
            have_last = false;
            break;
        }
        last = *final_of(cid);
        have_last = true;
        if (last.phase() != C::REJECTED || last.detail().rfind(no_state, 0) != 0) {
            break;
        }
    }
    if (!have_last) {
        stop = true;
        feeder.join();
        std::fprintf(stderr, "nosecap_fastdds verify: no final clearance_status of command %u "
                             "within 30 s\n", cid);
        return finish(1);
    }
    // The run's last poses drain: until none has come for 200 ms (at most 5 s).
    size_t n = 0;
    Clock::time_point drain_end = Clock::now() + std::chrono::seconds(5);
    for (;;) {
        {
            std::lock_guard<std::mutex> l(got.m);
            n = got.poses.size();
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        std::lock_guard<std::mutex> l(got.m);
        if (got.poses.size() == n || Clock::now() > drain_end) {
            break;
        }
    }
    stop = true;
    feeder.join();
    std::vector<geometry_msgs::msg::PoseStamped> poses;
    {
        std::lock_guard<std::mutex> l(got.m);
        poses.assign(got.poses.begin() + static_cast<long>(poses_before), got.poses.end());
    }
    if (last.phase() != C::REJECTED && poses.empty()) {
        std::fprintf(stderr, "nosecap_fastdds verify: cap_pose matched, nothing received during "
                             "command %u\n", last.command_id());
        return finish(3);
    }
    std::string o = "{";
    o += "\"attempts\": " + std::to_string(attempts);
    o += ", \"command_id\": " + std::to_string(last.command_id());
    o += ", \"phase\": " + std::to_string(static_cast<unsigned>(last.phase()));
    o += ", \"detail\": " + json_string(last.detail());
    o += ", \"frame_id\": " + json_string(last.header().frame_id());
    o += ", \"stamp_ns\": " + std::to_string(stamp_ns(last.header().stamp()));
    o += ", \"min_clearance_bits\": " + std::to_string(bits(last.min_clearance()));
    o += ", \"elapsed_bits\": " + std::to_string(bits(last.elapsed()));
    o += ", \"cap_pose_count\": " + std::to_string(poses.size());
    if (!poses.empty()) {
        const geometry_msgs::msg::PoseStamped& l = poses.back();
        const auto& pos = l.pose().position();
        const auto& q = l.pose().orientation();
        o += ", \"cap_pose_first_stamp_ns\": " + std::to_string(stamp_ns(poses.front().header().stamp()));
        o += ", \"cap_pose_last\": {\"stamp_ns\": " + std::to_string(stamp_ns(l.header().stamp()));
        o += ", \"frame_id\": " + json_string(l.header().frame_id());
        o += ", \"x_bits\": " + std::to_string(bits(pos.x()));
        o += ", \"y_bits\": " + std::to_string(bits(pos.y()));
        o += ", \"z_bits\": " + std::to_string(bits(pos.z()));
        o += ", \"qx_bits\": " + std::to_string(bits(q.x()));
        o += ", \"qy_bits\": " + std::to_string(bits(q.y()));
        o += ", \"qz_bits\": " + std::to_string(bits(q.z()));
        o += ", \"qw_bits\": " + std::to_string(bits(q.w())) + "}";
    }
    o += "}";
    std::printf("%s\n", o.c_str());
    std::fflush(stdout);
    return finish(0);
}

// A positive run count, or -1 (it names the bad value).
int parse_runs(const char* what, const char* v)
{
    char* end = nullptr;
    long n = std::strtol(v, &end, 10);
    if (end == v || *end != '\0' || n < 1 || n > 10000000) {
        std::fprintf(stderr, "nosecap_fastdds client: %s=%s is not a run count (1 to 10000000)\n",
                     what, v);
        return -1;
    }
    return static_cast<int>(n);
}

int usage()
{
    std::fprintf(stderr, "usage: nosecap_fastdds echo\n"
                         "       nosecap_fastdds client [--runs N] [--first-id ID] [--target both|node|echo]\n"
                         "       nosecap_fastdds verify --id ID [--ns NS] [--free-flight]\n");
    return 2;
}

// `nosecap_fastdds verify ...`: its arguments, then verify().
int verify_main(int argc, char** argv)
{
    uint32_t id = 0;
    std::string ns;
    bool free_flight = false;
    for (int k = 2; k < argc; ++k) {
        std::string a = argv[k];
        if (a == "--id" && k + 1 < argc) {
            char* end = nullptr;
            const char* v = argv[++k];
            unsigned long n = std::strtoul(v, &end, 10);
            if (end == v || *end != '\0' || n < 1 || n > 4000000000UL) {
                std::fprintf(stderr, "nosecap_fastdds verify: --id=%s is not an id (1 to "
                                     "4000000000)\n", v);
                return 2;
            }
            id = static_cast<uint32_t>(n);
        } else if (a == "--ns" && k + 1 < argc) {
            ns = argv[++k];
            if (ns == "/") {
                ns.clear();
            }
            if (!ns.empty() && (ns[0] != '/' || ns.back() == '/')) {
                std::fprintf(stderr, "nosecap_fastdds verify: --ns=%s is not an absolute "
                                     "namespace (e.g. /sim)\n", ns.c_str());
                return 2;
            }
        } else if (a == "--free-flight") {
            free_flight = true;
        } else {
            return usage();
        }
    }
    if (id == 0) {
        return usage();
    }
    return verify(id, ns, free_flight);
}

}  // namespace

int main(int argc, char** argv)
{
    // SIGTERM and SIGINT are taken by sigwait (echo) or end the client by default; block them
    // before Fast DDS starts its threads so that they reach the waiting thread.
    if (argc < 2) {
        return usage();
    }
    std::string mode = argv[1];
    if (mode == "echo") {
        sigset_t set;
        sigemptyset(&set);
        sigaddset(&set, SIGTERM);
        sigaddset(&set, SIGINT);
        pthread_sigmask(SIG_BLOCK, &set, nullptr);
        return echo();
    }
    if (mode == "verify") {
        return verify_main(argc, argv);
    }
    if (mode != "client") {
        return usage();
    }
    int runs = 200;
    if (const char* r = std::getenv("NODE_BENCH_RUNS")) {
        runs = parse_runs("NODE_BENCH_RUNS", r);
    }
    std::string target = "both";
    uint32_t first_id = 1;
    for (int k = 2; k < argc; ++k) {
        std::string a = argv[k];
        if (a == "--runs" && k + 1 < argc) {
            runs = parse_runs("--runs", argv[++k]);
        } else if (a == "--first-id" && k + 1 < argc) {
            char* end = nullptr;
            const char* v = argv[++k];
            unsigned long n = std::strtoul(v, &end, 10);
            if (end == v || *end != '\0' || n < 1 || n > 4000000000UL) {
                std::fprintf(stderr, "nosecap_fastdds client: --first-id=%s is not an id (1 to "
                                     "4000000000)\n", v);
                return 2;
            }
            first_id = static_cast<uint32_t>(n);
        } else if (a == "--target" && k + 1 < argc) {
            target = argv[++k];
        } else {
            return usage();
        }
    }
    if (runs < 1) {
        return 2;
    }
    if (target != "both" && target != "node" && target != "echo") {
        return usage();
    }
    return client(runs, first_id, target != "echo", target != "node");
}
