// A C-ABI shim over Box2D 2.4.1 exposing what a BipedalWalker needs, in the style of
// wrapped2d's frontend: `Type_verb_noun` functions with `self` first, def structs flattened into
// scalars, bodies and joints addressed by integer handles (indices into shim-owned tables), and
// the contact listener and ray-cast callbacks living here, writing into POD structs. No C++
// exception and no callback crosses the C ABI.
#include <box2d/box2d.h>

#include <cmath>
#include <cstdint>
#include <mutex>
#include <new>
#include <vector>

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

}  // extern "C"

namespace {

class Listener final : public b2ContactListener {
public:
    B2ShimContacts flags{0, 0};

    static uint32_t tags(b2Contact* c) {
        return static_cast<uint32_t>(c->GetFixtureA()->GetBody()->GetUserData().pointer) |
               static_cast<uint32_t>(c->GetFixtureB()->GetBody()->GetUserData().pointer);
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

// Lets the shim set a revolute motor without Box2D 2.4's wake-on-change side effect, so the
// 2.3 wake rule can be reproduced (see RevoluteJoint_set_motor). Forming a pointer to a
// protected member through the derived class is ordinary C++; no object of this type exists.
struct RevoluteAccess : b2RevoluteJoint {
    static float b2RevoluteJoint::*speed() { return &RevoluteAccess::m_motorSpeed; }
    static float b2RevoluteJoint::*torque() { return &RevoluteAccess::m_maxMotorTorque; }
};

std::once_flag g_registry_once;
bool g_registry_ok = false;

// Box2D lazily fills b2Contact::s_registers on the first contact creation, without a lock.
// Create one contact in a throw-away world, once, before any shim world exists.
void init_contact_registry() {
    std::call_once(g_registry_once, [] {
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
    });
}

}  // namespace

struct B2ShimWorld {
    b2World world;
    Listener listener;
    std::vector<b2Body*> bodies;
    std::vector<b2RevoluteJoint*> joints;

    explicit B2ShimWorld(b2Vec2 g) : world(g) { world.SetContactListener(&listener); }
    ~B2ShimWorld() { world.SetContactListener(nullptr); }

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
};

namespace {
b2Filter make_filter(uint16_t category, uint16_t mask) {
    b2Filter f;
    f.categoryBits = category;
    f.maskBits = mask;
    f.groupIndex = 0;
    return f;
}
}  // namespace

extern "C" {

// Status codes.
enum { B2SHIM_OK = 0, B2SHIM_BAD_HANDLE = -1, B2SHIM_BAD_ARGUMENT = -2, B2SHIM_NO_MEMORY = -3 };

int32_t B2Shim_max_polygon_vertices(void) { return b2_maxPolygonVertices; }

bool B2Shim_contact_registry_ready(void) {
    init_contact_registry();
    return g_registry_ok;
}

B2ShimWorld* World_create(float gx, float gy) {
    init_contact_registry();
    try {
        return new B2ShimWorld(b2Vec2(gx, gy));
    } catch (...) {
        return nullptr;
    }
}

void World_destroy(B2ShimWorld* self) { delete self; }

void World_step(B2ShimWorld* self, float dt, int32_t velocity_iterations,
                int32_t position_iterations) {
    self->world.Step(dt, velocity_iterations, position_iterations);
}

int32_t World_get_body_count(const B2ShimWorld* self) { return self->world.GetBodyCount(); }

int32_t World_get_contact_count(const B2ShimWorld* self) {
    return self->world.GetContactCount();
}

// A static body at the origin with one two-sided edge fixture (gym's terrain piece).
// Returns the body handle, or a negative status.
int32_t World_create_static_edge(B2ShimWorld* self, float x1, float y1, float x2, float y2,
                                 float friction, uint16_t category, uint16_t mask) {
    try {
        b2BodyDef bd;
        bd.type = b2_staticBody;
        b2Body* b = self->world.CreateBody(&bd);
        b2EdgeShape edge;
        edge.SetTwoSided(b2Vec2(x1, y1), b2Vec2(x2, y2));
        b2FixtureDef fd;
        fd.shape = &edge;
        fd.friction = friction;
        fd.filter = make_filter(category, mask);
        b->CreateFixture(&fd);
        return self->add_body(b);
    } catch (...) {
        return B2SHIM_NO_MEMORY;
    }
}

// A dynamic body with no fixture; `contact_tag` is reported by the contact listener.
int32_t World_create_dynamic_body(B2ShimWorld* self, float x, float y, float angle,
                                  uint32_t contact_tag) {
    try {
        b2BodyDef bd;
        bd.type = b2_dynamicBody;
        bd.position.Set(x, y);
        bd.angle = angle;
        bd.userData.pointer = static_cast<uintptr_t>(contact_tag);
        return self->add_body(self->world.CreateBody(&bd));
    } catch (...) {
        return B2SHIM_NO_MEMORY;
    }
}

namespace {
int32_t attach(b2Body* b, const b2Shape* shape, float density, float friction,
               float restitution, uint16_t category, uint16_t mask) {
    b2FixtureDef fd;
    fd.shape = shape;
    fd.density = density;
    fd.friction = friction;
    fd.restitution = restitution;
    fd.filter = make_filter(category, mask);
    b->CreateFixture(&fd);
    return B2SHIM_OK;
}
}  // namespace

// A convex polygon fixture from `n` interleaved (x, y) body-frame vertices (3 ≤ n ≤ 8).
int32_t World_create_polygon_fixture(B2ShimWorld* self, int32_t body, const float* xy,
                                     int32_t n, float density, float friction,
                                     float restitution, uint16_t category, uint16_t mask) {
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
    return attach(b, &shape, density, friction, restitution, category, mask);
}

// A centred box fixture of half-extents (hx, hy) (`b2PolygonShape::SetAsBox`).
int32_t World_create_box_fixture(B2ShimWorld* self, int32_t body, float hx, float hy,
                                 float density, float friction, float restitution,
                                 uint16_t category, uint16_t mask) {
    b2Body* b = self->body(body);
    if (b == nullptr) return B2SHIM_BAD_HANDLE;
    if (!(hx > 0.0f && hy > 0.0f && std::isfinite(hx) && std::isfinite(hy)))
        return B2SHIM_BAD_ARGUMENT;
    b2PolygonShape shape;
    shape.SetAsBox(hx, hy);
    return attach(b, &shape, density, friction, restitution, category, mask);
}

// Destroy a body and the joints attached to it (their handles become invalid).
int32_t World_destroy_body(B2ShimWorld* self, int32_t body) {
    b2Body* b = self->body(body);
    if (b == nullptr) return B2SHIM_BAD_HANDLE;
    for (b2JointEdge* e = b->GetJointList(); e != nullptr; e = e->next) {
        uintptr_t slot = e->joint->GetUserData().pointer;
        if (slot > 0 && slot <= self->joints.size()) self->joints[slot - 1] = nullptr;
    }
    self->world.DestroyBody(b);
    self->bodies[static_cast<size_t>(body)] = nullptr;
    return B2SHIM_OK;
}

// A revolute joint between bodies a and b. Returns the joint handle or a negative status.
int32_t World_create_revolute_joint(B2ShimWorld* self, int32_t body_a, int32_t body_b,
                                    float anchor_ax, float anchor_ay, float anchor_bx,
                                    float anchor_by, float reference_angle,
                                    bool enable_motor, float motor_speed,
                                    float max_motor_torque, bool enable_limit,
                                    float lower_angle, float upper_angle,
                                    bool collide_connected) {
    b2Body* a = self->body(body_a);
    b2Body* b = self->body(body_b);
    if (a == nullptr || b == nullptr || a == b) return B2SHIM_BAD_HANDLE;
    try {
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
        jd.userData.pointer = static_cast<uintptr_t>(self->joints.size() + 1);
        auto* j = static_cast<b2RevoluteJoint*>(self->world.CreateJoint(&jd));
        self->joints.push_back(j);
        return static_cast<int32_t>(self->joints.size() - 1);
    } catch (...) {
        return B2SHIM_NO_MEMORY;
    }
}

int32_t Body_apply_force_to_center(B2ShimWorld* self, int32_t body, float fx, float fy,
                                   bool wake) {
    b2Body* b = self->body(body);
    if (b == nullptr) return B2SHIM_BAD_HANDLE;
    b->ApplyForceToCenter(b2Vec2(fx, fy), wake);
    return B2SHIM_OK;
}

int32_t Body_get_state(const B2ShimWorld* self, int32_t body, B2ShimBodyState* out) {
    const b2Body* b = self->body(body);
    if (b == nullptr || out == nullptr) return B2SHIM_BAD_HANDLE;
    const b2Vec2& p = b->GetPosition();
    const b2Vec2& v = b->GetLinearVelocity();
    *out = B2ShimBodyState{p.x, p.y, b->GetAngle(), v.x, v.y, b->GetAngularVelocity()};
    return B2SHIM_OK;
}

int32_t Body_is_awake(const B2ShimWorld* self, int32_t body) {
    const b2Body* b = self->body(body);
    if (b == nullptr) return B2SHIM_BAD_HANDLE;
    return b->IsAwake() ? 1 : 0;
}

int32_t RevoluteJoint_get_state(const B2ShimWorld* self, int32_t joint, B2ShimJointState* out) {
    const b2RevoluteJoint* j = self->joint(joint);
    if (j == nullptr || out == nullptr) return B2SHIM_BAD_HANDLE;
    *out = B2ShimJointState{j->GetJointAngle(), j->GetJointSpeed()};
    return B2SHIM_OK;
}

// Set motor speed and maximum torque with Box2D 2.3's wake rule (what pybox2d, and so gym,
// runs): wake either body only if it sleeps. Box2D 2.4's setters instead wake and reset the
// sleep timer whenever the value changes.
int32_t RevoluteJoint_set_motor(B2ShimWorld* self, int32_t joint, float speed,
                                float max_torque) {
    b2RevoluteJoint* j = self->joint(joint);
    if (j == nullptr) return B2SHIM_BAD_HANDLE;
    b2Body* a = j->GetBodyA();
    b2Body* b = j->GetBodyB();
    if (!a->IsAwake()) a->SetAwake(true);
    if (!b->IsAwake()) b->SetAwake(true);
    j->*RevoluteAccess::speed() = speed;
    j->*RevoluteAccess::torque() = max_torque;
    return B2SHIM_OK;
}

void World_get_contacts(const B2ShimWorld* self, B2ShimContacts* out) {
    if (out != nullptr) *out = self->listener.flags;
}

void World_clear_contacts(B2ShimWorld* self) { self->listener.flags = B2ShimContacts{0, 0}; }

// Cast `n` rays; fractions[i] is the closest hit along ray i among fixtures whose category
// shares a bit with `category_mask`, 1 when nothing is hit, NaN for a non-finite ray.
void World_ray_cast_closest(const B2ShimWorld* self, const B2ShimRay* rays, int32_t n,
                            uint16_t category_mask, float* fractions) {
    if (rays == nullptr || fractions == nullptr) return;
    ClosestFiltered cb;
    cb.mask = category_mask;
    for (int32_t i = 0; i < n; ++i) {
        const B2ShimRay& r = rays[i];
        b2Vec2 p1(r.x1, r.y1), p2(r.x2, r.y2);
        if (!p1.IsValid() || !p2.IsValid() || (p1.x == p2.x && p1.y == p2.y)) {
            fractions[i] = std::nanf("");
            continue;
        }
        cb.fraction = 1.0f;
        self->world.RayCast(&cb, p1, p2);
        fractions[i] = cb.fraction;
    }
}

}  // extern "C"
