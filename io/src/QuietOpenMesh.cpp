#include "volclip/io/QuietOpenMesh.h"

#include <OpenMesh/Core/System/omstream.hh>

namespace volclip::io {

QuietOpenMesh::QuietOpenMesh()
    : errorsWereOn_(::omerr().is_enabled()), logWasOn_(::omlog().is_enabled())
{
    ::omerr().disable();
    ::omlog().disable();
}

QuietOpenMesh::~QuietOpenMesh()
{
    if (errorsWereOn_) ::omerr().enable();
    if (logWasOn_) ::omlog().enable();
}

} // namespace volclip::io
