// Confining Cyclone's sockets to loopback. Cyclone 0.10.2 binds its receive sockets to the
// wildcard address whatever the configuration names (measured here; docs/dds.md, "Loopback at
// the socket level"), so under the built-in loopback configuration a datagram from any interface
// would reach its parser. Domain::open therefore binds every UDP socket the domain created to the
// device `lo` (SO_BINDTODEVICE): the kernel then delivers to it only what arrives on `lo`
// (`ss -uanp` shows 0.0.0.0%lo:PORT). docs/dds.md says why this way.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <utility>

namespace cimarl::dds {

// This process's IPv4/IPv6 UDP sockets as (fd, inode) pairs (/proc/self/fd), so that a socket
// closed and its number reused between two calls counts as a new one.
std::set<std::pair<int, uint64_t>> udp_sockets();

// Binds each socket of `sockets` to the device `device` (SO_BINDTODEVICE); returns how many.
// Throws DdsError naming the socket and the errno on the first that fails (Linux < 5.7
// needs CAP_NET_RAW for it).
int bind_to_device(const std::set<std::pair<int, uint64_t>>& sockets, const std::string& device);

// The device a socket is bound to ("" for none); "?" if it cannot be read.
std::string bound_device(int fd);

}  // namespace cimarl::dds
