// A C-ABI shim exposing what a BipedalWalker needs from Box2D, in the style of wrapped2d's
// frontend: `Type_verb_noun` functions with the world first, def structs flattened into scalars,
// bodies and joints addressed by integer handles (indices into shim-owned tables), and the
// contact listener and ray-cast callbacks living here, writing into POD structs.
//
// One source, compiled twice by build.rs:
//   - against the system Box2D 2.4.1 (`<box2d/box2d.h>`), with B2SHIM_PREFIX=b2s241_;
//   - against pybox2d's Box2D 2.3.0 core, compiled by build.rs inside `namespace b23`, with
//     B2SHIM_BOX2D23 defined and B2SHIM_PREFIX=b2s23_.
// Both export the same C signatures under their own prefix; B2SHIM_NS keeps each copy's C++
// internals apart. No C++ exception and no callback crosses the C ABI: every entry point
// catches everything and returns a status. In the 2.3 build `b2Assert` throws (build.rs patches
// it), so a failed assertion becomes B2SHIM_ASSERTION and poisons the world; in 2.4.1 it aborts,
// which is why the Rust safe layer validates every argument before calling.

#if defined(B2SHIM_BOX2D23)
#include "b23_prelude.h"
namespace b23 {
#include <Box2D/Box2D.h>
}
#else
#include <box2d/box2d.h>
#endif

#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <new>
#include <vector>

#if !defined(B2SHIM_PREFIX) || !defined(B2SHIM_NS)
#error "build.rs defines B2SHIM_PREFIX and B2SHIM_NS"
#endif
#define B2SHIM_CAT2(a, b) a##b
#define B2SHIM_CAT(a, b) B2SHIM_CAT2(a, b)
#define B2SHIM(name) B2SHIM_CAT(B2SHIM_PREFIX, name)

extern "C" {

// Contact flags written by the shim's contact listener. Each body carries a 32-bit contact tag
// (0 for untagged bodies); a contact's tags are the OR of its two bodies' tags.
struct B2ShimContacts {
    // Tags that took part in any BeginContact since the last clear (sticky).
    uint32_t begun;
    // Tags set by BeginContact and cleared by EndContact (a flag, not a count: gym semantics).
    uint32_t touching;
};

// A body's kinematic state (world frame).
struct B2ShimBodyState {
    float x, y, angle, vx, vy, omega;
};

// A revolute joint's state.
struct B2ShimJointState {
    float angle, speed;
};

// A ray segment from (x1, y1) to (x2, y2).
struct B2ShimRay {
    float x1, y1, x2, y2;
};

// Status codes.
enum {
    B2SHIM_OK = 0,
    B2SHIM_BAD_HANDLE = -1,
    B2SHIM_BAD_ARGUMENT = -2,
    B2SHIM_NO_MEMORY = -3,
    // A Box2D assertion failed during this call (2.3 only); the world is poisoned.
    B2SHIM_ASSERTION = -4,
    // An earlier assertion poisoned this world; nothing more is done with it.
    B2SHIM_POISONED = -5,
    // Some other C++ exception.
    B2SHIM_INTERNAL = -6,
};

}  // extern "C"

namespace B2SHIM_NS {

#if defined(B2SHIM_BOX2D23)
using namespace b23;
using Assertion = b23::b2AssertException;
#else
// Box2D 2.4.1 aborts on a failed assertion; this type is never thrown.
struct Assertion {
    const char* expression;
};
#endif

// Rays farther out than this (m) are not cast: Box2D's tree traversal would overflow.
constexpr float kMaxRayCoordinate = 1.0e5f;

uintptr_t body_tag(const b2Body* b) {
#if defined(B2SHIM_BOX2D23)
    return reinterpret_cast<uintptr_t>(b->GetUserData());
#else
    return const_cast<b2Body*>(b)->GetUserData().pointer;
#endif
}

uintptr_t joint_slot(b2Joint* j) {
#if defined(B2SHIM_BOX2D23)
    return reinterpret_cast<uintptr_t>(j->GetUserData());
#else
    return j->GetUserData().pointer;
#endif
}

class Listener final : public b2ContactListener {
public:
    B2ShimContacts flags{0, 0};

    static uint32_t tags(b2Contact* c) {
        return static_cast<uint32_t>(body_tag(c->GetFixtureA()->GetBody())) |
               static_cast<uint32_t>(body_tag(c->GetFixtureB()->GetBody()));
    }
    void BeginContact(b2Contact* c) override {
        uint32_t t = tags(c);
        flags.begun |= t;
        flags.touching |= t;
    }
    void EndContact(b2Contact* c) override { flags.touching &= ~tags(c); }
};

// gym's LidarCallback: skip fixtures whose category has none of `mask`, clip to the reported
// fraction, so the last report is the closest hit.
class ClosestFiltered final : public b2RayCastCallback {
public:
    uint16_t mask = 0;
    float fraction = 1.0f;
    float ReportFixture(b2Fixture* f, const b2Vec2&, const b2Vec2&, float fr) override {
        if ((f->GetFilterData().categoryBits & mask) == 0) return -1.0f;
        fraction = fr;
        return fr;
    }
};

#if !defined(B2SHIM_BOX2D23)
// Lets the shim set a revolute motor without Box2D 2.4's wake-on-change side effect, so the
// 2.3 wake rule can be reproduced (see RevoluteJoint_set_motor). Forming a pointer to a
// protected member through the derived class is ordinary C++; no object of this type exists.
struct RevoluteAccess : b2RevoluteJoint {
    static float b2RevoluteJoint::*speed() { return &RevoluteAccess::m_motorSpeed; }
    static float b2RevoluteJoint::*torque() { return &RevoluteAccess::m_maxMotorTorque; }
};
#endif

std::once_flag g_registry_once;
bool g_registry_ok = false;

// Box2D lazily fills b2Contact::s_registers on the first contact creation, without a lock.
// Create one contact in a throw-away world, once, before any shim world exists.
void init_contact_registry() {
    std::call_once(g_registry_once, [] {
        try {
            b2World w(b2Vec2(0.0f, -10.0f));
            b2BodyDef gd;
            b2Body* ground = w.CreateBody(&gd);
            b2PolygonShape box;
            box.SetAsBox(1.0f, 1.0f);
            ground->CreateFixture(&box, 0.0f);
            b2BodyDef bd;
            bd.type = b2_dynamicBody;
            bd.position.Set(0.0f, 0.5f);
            b2Body* body = w.CreateBody(&bd);
            body->CreateFixture(&box, 1.0f);
            w.Step(1.0f / 60.0f, 1, 1);
            g_registry_ok = w.GetContactCount() > 0;
        } catch (...) {
            g_registry_ok = false;
        }
    });
}

struct World {
    b2World world;
    Listener listener;
    std::vector<b2Body*> bodies;
    std::vector<b2RevoluteJoint*> joints;
    // Set when a Box2D assertion failed inside a call: the world's invariants may be broken.
    bool poisoned = false;
    char assertion[256] = {0};

    explicit World(b2Vec2 g) : world(g) { world.SetContactListener(&listener); }
    ~World() { world.SetContactListener(nullptr); }

    b2Body* body(int32_t i) const {
        if (i < 0 || static_cast<size_t>(i) >= bodies.size()) return nullptr;
        return bodies[static_cast<size_t>(i)];
    }
    b2RevoluteJoint* joint(int32_t i) const {
        if (i < 0 || static_cast<size_t>(i) >= joints.size()) return nullptr;
        return joints[static_cast<size_t>(i)];
    }
    int32_t add_body(b2Body* b) {
        bodies.push_back(b);
        return static_cast<int32_t>(bodies.size() - 1);
    }
    void poison(const Assertion& a) {
        poisoned = true;
        std::strncpy(assertion, a.expression != nullptr ? a.expression : "?",
                     sizeof(assertion) - 1);
    }
};

b2Filter make_filter(uint16_t category, uint16_t mask) {
    b2Filter f;
    f.categoryBits = category;
    f.maskBits = mask;
    f.groupIndex = 0;
    return f;
}

void attach(b2Body* b, const b2Shape* shape, float density, float friction, float restitution,
            uint16_t category, uint16_t mask) {
    b2FixtureDef fd;
    fd.shape = shape;
    fd.density = density;
    fd.friction = friction;
    fd.restitution = restitution;
    fd.filter = make_filter(category, mask);
    b->CreateFixture(&fd);
}

bool ray_ok(const b2Vec2& p1, const b2Vec2& p2) {
    if (!p1.IsValid() || !p2.IsValid()) return false;
    for (float v : {p1.x, p1.y, p2.x, p2.y}) {
        if (std::fabs(v) > kMaxRayCoordinate) return false;
    }
    // Box2D asserts a positive squared length, computed in float as here.
    b2Vec2 d = p2 - p1;
    return d.LengthSquared() > 0.0f;
}

}  // namespace B2SHIM_NS

using B2SHIM_NS::World;
#if defined(B2SHIM_BOX2D23)
// This translation unit sees no other Box2D, so the extern "C" functions may name b23's types
// unqualified, exactly as the 2.4.1 build names the global ones.
using namespace b23;
#endif

// Every entry point that touches a world runs its body inside GUARDED(self, ...): a poisoned
// world is refused, a failed assertion poisons it, and no exception escapes.
#define GUARDED(self, ...)                                    \
    if ((self) == nullptr) return B2SHIM_BAD_HANDLE;          \
    if ((self)->poisoned) return B2SHIM_POISONED;             \
    try {                                                     \
        __VA_ARGS__                                           \
    } catch (const B2SHIM_NS::Assertion& a) {                 \
        const_cast<World*>(self)->poison(a);                  \
        return B2SHIM_ASSERTION;                              \
    } catch (const std::bad_alloc&) {                         \
        return B2SHIM_NO_MEMORY;                              \
    } catch (...) {                                           \
        return B2SHIM_INTERNAL;                               \
    }

extern "C" {

// `b2_maxPolygonVertices` of this Box2D (8 in 2.4.1, 16 in pybox2d's 2.3.0).
int32_t B2SHIM(max_polygon_vertices)(void) { return b2_maxPolygonVertices; }

// `b2_version` as the library states it (2.4.1 says 2.4.0: upstream never bumped it).
void B2SHIM(version)(int32_t* major, int32_t* minor, int32_t* revision) {
    if (major != nullptr) *major = b2_version.major;
    if (minor != nullptr) *minor = b2_version.minor;
    if (revision != nullptr) *revision = b2_version.revision;
}

bool B2SHIM(contact_registry_ready)(void) {
    B2SHIM_NS::init_contact_registry();
    return B2SHIM_NS::g_registry_ok;
}

World* B2SHIM(World_create)(float gx, float gy) {
    B2SHIM_NS::init_contact_registry();
    try {
        return new World(b2Vec2(gx, gy));
    } catch (...) {
        return nullptr;
    }
}

// Destroy a world. A poisoned world is leaked instead: its allocators may hold live blocks,
// and Box2D's destructors assert on that.
void B2SHIM(World_destroy)(World* self) {
    if (self == nullptr || self->poisoned) return;
#if defined(B2SHIM_BOX2D23)
    // Destructors may not throw: while this world is torn down, a failed 2.3 assertion is
    // counted instead (b2AssertSwallowed), never thrown.
    ++b23::b2AssertSuppressed;
#endif
    try {
        delete self;
    } catch (...) {
    }
#if defined(B2SHIM_BOX2D23)
    --b23::b2AssertSuppressed;
#endif
}

// Whether an assertion poisoned the world; copies the failed expression into `buf`.
bool B2SHIM(World_is_poisoned)(const World* self, char* buf, int32_t len) {
    if (self == nullptr || !self->poisoned) return false;
    if (buf != nullptr && len > 0) {
        std::strncpy(buf, self->assertion, static_cast<size_t>(len) - 1);
        buf[len - 1] = '\0';
    }
    return true;
}

int32_t B2SHIM(World_step)(World* self, float dt, int32_t velocity_iterations,
                           int32_t position_iterations) {
    GUARDED(self, {
        self->world.Step(dt, velocity_iterations, position_iterations);
        return B2SHIM_OK;
    })
}

int32_t B2SHIM(World_get_body_count)(const World* self) {
    if (self == nullptr) return B2SHIM_BAD_HANDLE;
    return self->world.GetBodyCount();
}

int32_t B2SHIM(World_get_contact_count)(const World* self) {
    if (self == nullptr) return B2SHIM_BAD_HANDLE;
    return self->world.GetContactCount();
}

// A static body at the origin with one two-sided edge fixture (gym's terrain piece).
// Returns the body handle, or a negative status.
int32_t B2SHIM(World_create_static_edge)(World* self, float x1, float y1, float x2, float y2,
                                         float friction, uint16_t category, uint16_t mask) {
    GUARDED(self, {
        self->bodies.reserve(self->bodies.size() + 1);
        b2BodyDef bd;
        bd.type = b2_staticBody;
        b2Body* b = self->world.CreateBody(&bd);
        b2EdgeShape edge;
#if defined(B2SHIM_BOX2D23)
        edge.Set(b2Vec2(x1, y1), b2Vec2(x2, y2));
#else
        edge.SetTwoSided(b2Vec2(x1, y1), b2Vec2(x2, y2));
#endif
        b2FixtureDef fd;
        fd.shape = &edge;
        fd.friction = friction;
        fd.filter = B2SHIM_NS::make_filter(category, mask);
        b->CreateFixture(&fd);
        return self->add_body(b);
    })
}

// A dynamic body with no fixture; `contact_tag` is reported by the contact listener.
int32_t B2SHIM(World_create_dynamic_body)(World* self, float x, float y, float angle,
                                          uint32_t contact_tag) {
    GUARDED(self, {
        self->bodies.reserve(self->bodies.size() + 1);
        b2BodyDef bd;
        bd.type = b2_dynamicBody;
        bd.position.Set(x, y);
        bd.angle = angle;
#if defined(B2SHIM_BOX2D23)
        bd.userData = reinterpret_cast<void*>(static_cast<uintptr_t>(contact_tag));
#else
        bd.userData.pointer = static_cast<uintptr_t>(contact_tag);
#endif
        return self->add_body(self->world.CreateBody(&bd));
    })
}

// A convex polygon fixture from `n` interleaved (x, y) body-frame vertices
// (3 ≤ n ≤ b2_maxPolygonVertices).
int32_t B2SHIM(World_create_polygon_fixture)(World* self, int32_t body, const float* xy,
                                             int32_t n, float density, float friction,
                                             float restitution, uint16_t category,
                                             uint16_t mask) {
    GUARDED(self, {
        b2Body* b = self->body(body);
        if (b == nullptr) return B2SHIM_BAD_HANDLE;
        if (xy == nullptr || n < 3 || n > b2_maxPolygonVertices) return B2SHIM_BAD_ARGUMENT;
        b2Vec2 v[b2_maxPolygonVertices];
        for (int32_t i = 0; i < n; ++i) {
            v[i].Set(xy[2 * i], xy[2 * i + 1]);
            if (!v[i].IsValid()) return B2SHIM_BAD_ARGUMENT;
        }
        b2PolygonShape shape;
        shape.Set(v, n);
        B2SHIM_NS::attach(b, &shape, density, friction, restitution, category, mask);
        return B2SHIM_OK;
    })
}

// A centred box fixture of half-extents (hx, hy) (`b2PolygonShape::SetAsBox`).
int32_t B2SHIM(World_create_box_fixture)(World* self, int32_t body, float hx, float hy,
                                         float density, float friction, float restitution,
                                         uint16_t category, uint16_t mask) {
    GUARDED(self, {
        b2Body* b = self->body(body);
        if (b == nullptr) return B2SHIM_BAD_HANDLE;
        if (!(hx > 0.0f && hy > 0.0f && std::isfinite(hx) && std::isfinite(hy)))
            return B2SHIM_BAD_ARGUMENT;
        b2PolygonShape shape;
        shape.SetAsBox(hx, hy);
        B2SHIM_NS::attach(b, &shape, density, friction, restitution, category, mask);
        return B2SHIM_OK;
    })
}

// Destroy a body and the joints attached to it (their handles become invalid).
int32_t B2SHIM(World_destroy_body)(World* self, int32_t body) {
    GUARDED(self, {
        b2Body* b = self->body(body);
        if (b == nullptr) return B2SHIM_BAD_HANDLE;
        for (b2JointEdge* e = b->GetJointList(); e != nullptr; e = e->next) {
            uintptr_t slot = B2SHIM_NS::joint_slot(e->joint);
            if (slot > 0 && slot <= self->joints.size()) self->joints[slot - 1] = nullptr;
        }
        self->world.DestroyBody(b);
        self->bodies[static_cast<size_t>(body)] = nullptr;
        return B2SHIM_OK;
    })
}

// A revolute joint between bodies a and b. Returns the joint handle or a negative status.
int32_t B2SHIM(World_create_revolute_joint)(World* self, int32_t body_a, int32_t body_b,
                                            float anchor_ax, float anchor_ay, float anchor_bx,
                                            float anchor_by, float reference_angle,
                                            bool enable_motor, float motor_speed,
                                            float max_motor_torque, bool enable_limit,
                                            float lower_angle, float upper_angle,
                                            bool collide_connected) {
    GUARDED(self, {
        b2Body* a = self->body(body_a);
        b2Body* b = self->body(body_b);
        if (a == nullptr || b == nullptr || a == b) return B2SHIM_BAD_HANDLE;
        self->joints.reserve(self->joints.size() + 1);
        b2RevoluteJointDef jd;
        jd.bodyA = a;
        jd.bodyB = b;
        jd.localAnchorA.Set(anchor_ax, anchor_ay);
        jd.localAnchorB.Set(anchor_bx, anchor_by);
        jd.referenceAngle = reference_angle;
        jd.enableMotor = enable_motor;
        jd.motorSpeed = motor_speed;
        jd.maxMotorTorque = max_motor_torque;
        jd.enableLimit = enable_limit;
        jd.lowerAngle = lower_angle;
        jd.upperAngle = upper_angle;
        jd.collideConnected = collide_connected;
        uintptr_t slot = static_cast<uintptr_t>(self->joints.size() + 1);
#if defined(B2SHIM_BOX2D23)
        jd.userData = reinterpret_cast<void*>(slot);
#else
        jd.userData.pointer = slot;
#endif
        auto* j = static_cast<b2RevoluteJoint*>(self->world.CreateJoint(&jd));
        self->joints.push_back(j);
        return static_cast<int32_t>(self->joints.size() - 1);
    })
}

int32_t B2SHIM(Body_apply_force_to_center)(World* self, int32_t body, float fx, float fy,
                                           bool wake) {
    GUARDED(self, {
        b2Body* b = self->body(body);
        if (b == nullptr) return B2SHIM_BAD_HANDLE;
        b->ApplyForceToCenter(b2Vec2(fx, fy), wake);
        return B2SHIM_OK;
    })
}

int32_t B2SHIM(Body_get_state)(const World* self, int32_t body, B2ShimBodyState* out) {
    GUARDED(self, {
        const b2Body* b = self->body(body);
        if (b == nullptr || out == nullptr) return B2SHIM_BAD_HANDLE;
        const b2Vec2& p = b->GetPosition();
        const b2Vec2& v = b->GetLinearVelocity();
        *out = B2ShimBodyState{p.x, p.y, b->GetAngle(), v.x, v.y, b->GetAngularVelocity()};
        return B2SHIM_OK;
    })
}

int32_t B2SHIM(Body_is_awake)(const World* self, int32_t body) {
    GUARDED(self, {
        const b2Body* b = self->body(body);
        if (b == nullptr) return B2SHIM_BAD_HANDLE;
        return b->IsAwake() ? 1 : 0;
    })
}

int32_t B2SHIM(RevoluteJoint_get_state)(const World* self, int32_t joint,
                                        B2ShimJointState* out) {
    GUARDED(self, {
        const b2RevoluteJoint* j = self->joint(joint);
        if (j == nullptr || out == nullptr) return B2SHIM_BAD_HANDLE;
        *out = B2ShimJointState{j->GetJointAngle(), j->GetJointSpeed()};
        return B2SHIM_OK;
    })
}

// Set motor speed and maximum torque with Box2D 2.3's wake rule (what pybox2d, and so gym,
// runs): wake either body only if it sleeps. The 2.3 build calls 2.3's own setters, which do
// exactly that; Box2D 2.4's setters instead wake and reset the sleep timer whenever the value
// changes, so the 2.4.1 build writes the fields directly.
int32_t B2SHIM(RevoluteJoint_set_motor)(World* self, int32_t joint, float speed,
                                        float max_torque) {
    GUARDED(self, {
        b2RevoluteJoint* j = self->joint(joint);
        if (j == nullptr) return B2SHIM_BAD_HANDLE;
#if defined(B2SHIM_BOX2D23)
        j->SetMotorSpeed(speed);
        j->SetMaxMotorTorque(max_torque);
#else
        b2Body* a = j->GetBodyA();
        b2Body* b = j->GetBodyB();
        if (!a->IsAwake()) a->SetAwake(true);
        if (!b->IsAwake()) b->SetAwake(true);
        j->*B2SHIM_NS::RevoluteAccess::speed() = speed;
        j->*B2SHIM_NS::RevoluteAccess::torque() = max_torque;
#endif
        return B2SHIM_OK;
    })
}

int32_t B2SHIM(World_get_contacts)(const World* self, B2ShimContacts* out) {
    if (self == nullptr || out == nullptr) return B2SHIM_BAD_HANDLE;
    *out = self->listener.flags;
    return B2SHIM_OK;
}

int32_t B2SHIM(World_clear_contacts)(World* self) {
    if (self == nullptr) return B2SHIM_BAD_HANDLE;
    self->listener.flags = B2ShimContacts{0, 0};
    return B2SHIM_OK;
}

// Cast `n` rays; fractions[i] is the closest hit along ray i among fixtures whose category
// shares a bit with `category_mask`, 1 when nothing is hit, NaN for a ray that is non-finite,
// of zero length or beyond 1e5 m.
int32_t B2SHIM(World_ray_cast_closest)(const World* self, const B2ShimRay* rays, int32_t n,
                                       uint16_t category_mask, float* fractions) {
    GUARDED(self, {
        if (n < 0 || (n > 0 && (rays == nullptr || fractions == nullptr)))
            return B2SHIM_BAD_ARGUMENT;
        B2SHIM_NS::ClosestFiltered cb;
        cb.mask = category_mask;
        for (int32_t i = 0; i < n; ++i) {
            const B2ShimRay& r = rays[i];
            b2Vec2 p1(r.x1, r.y1), p2(r.x2, r.y2);
            if (!B2SHIM_NS::ray_ok(p1, p2)) {
                fractions[i] = std::nanf("");
                continue;
            }
            cb.fraction = 1.0f;
            self->world.RayCast(&cb, p1, p2);
            fractions[i] = cb.fraction;
        }
        return B2SHIM_OK;
    })
}

}  // extern "C"
