// pbrtfilm's public API (stable within a major version; PBRTFILM_API_VERSION
// grows with every addition): sample dumps (pbrtfilm/dump.h), the film in
// process (pbrtfilm/reconstruct.h), and split and compare (pbrtfilm/tools.h).
#pragma once
#include "pbrtfilm/dump.h"
#include "pbrtfilm/reconstruct.h"
#include "pbrtfilm/tools.h"
#include "pbrtfilm/version.h"
