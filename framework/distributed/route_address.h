#pragma once
// Which of this machine's addresses its peers reach it by: the one its kernel routes toward the
// rendezvous master. A hostname resolving to loopback (as containers and many /etc/hosts files
// have it) would otherwise be what Gloo advertises, and ranks on other machines could not connect.
#include <string>

namespace effort {

/// The local address (numeric) of the route toward `host` (a name or an address); "" where it
/// cannot be resolved or no route leads there. Sends nothing.
std::string local_address_toward(const std::string& host);

/// The first address of an interface that is up and not loopback (IPv4 first), or "": where the
/// master is this machine by a name that resolves to loopback, what the others reach it by.
std::string first_external_address();

}  // namespace effort
